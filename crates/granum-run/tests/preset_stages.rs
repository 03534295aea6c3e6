//! Every preset, in its real geometry, through the start of each stage.
//!
//! The pour stages drop spheres from up to about twice the bed height; the
//! impacts at the bottom of such a column overlap far more than the slow
//! contacts of the shear stage, without anything being unstable. Each preset
//! must take its walls, fill and shear stages through the first few thousand
//! steps without a stop, and the pour must stay bounded: no sphere faster than
//! free fall from the top of the column allows, no overlap beyond the pour
//! limit.

use granum_io::scenario::Preset;
use granum_run::cell::{CellRun, Progress, Stage, POUR_OVERLAP_FRACTION};
use granum_run::run::cell_spec;

/// Advances `steps` steps, expecting no stop and no end of stage; returns the
/// largest particle speed and the largest overlap ratio seen at the checks.
fn advance_checked(run: &mut CellRun, steps: u64, what: &str) -> (f64, f64) {
    let mut v_max = 0.0f64;
    let mut ratio_max = 0.0f64;
    let chunk = 250;
    let mut done = 0;
    while done < steps {
        let n = chunk.min(steps - done);
        match run.advance(n) {
            Ok(Progress::Running) => {}
            Ok(Progress::StageDone { finished, .. }) => {
                // a preset whose stage settles this early is no test of the pour
                panic!("{what}: stage {} ended after {done} steps", finished.name())
            }
            Err(e) => panic!("{what}: stopped after {done} steps: {e}"),
        }
        done += run.last_steps;
        let p = run.sim.particles();
        for k in 0..p.len() {
            v_max = v_max.max(p.vel[k].length());
        }
        ratio_max = ratio_max.max(run.sim.diagnostics().max_overlap_ratio);
    }
    (v_max, ratio_max)
}

fn take_preset_through_stages(preset: Preset, walls: u64, fill: u64, shear: u64) {
    let scn = preset.scenario();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(2));
    let spec = cell_spec(&scn, threads);
    let name = preset.name();
    let mut run = CellRun::start(spec.clone()).expect("walls stage starts");
    assert_eq!(run.stage, Stage::Walls);
    assert_eq!(run.sim.particles().len(), spec.n_wall_stage);
    // a fall from the top of the poured column onto the bottom wall
    let top = (0..run.sim.particles().len())
        .map(|k| run.sim.particles().pos[k].z)
        .fold(0.0f64, f64::max);
    let v_fall = (2.0 * spec.gravity * (top + spec.wall_thickness)).sqrt();
    let (v, r) = advance_checked(&mut run, walls, &format!("{name} walls"));
    // collisions can pass momentum upwards, but a stable pour stays within a
    // small multiple of the free-fall speed (an unstable one does not)
    assert!(
        v < 2.0 * v_fall,
        "{name} walls: speed {v}, free fall {v_fall}"
    );
    assert!(
        r <= POUR_OVERLAP_FRACTION,
        "{name} walls: overlap ratio {r}"
    );
    eprintln!("{name} walls: {walls} steps, max speed {v:.3}, max overlap ratio {r:.3}");

    run.end_stage_now().expect("fill starts");
    assert_eq!(run.stage, Stage::Fill);
    let n_fixed = run
        .sim
        .particles()
        .kind
        .iter()
        .filter(|k| **k == granum_dem::Kind::Fixed)
        .count();
    assert!(
        n_fixed > 0,
        "{name}: the walls stage left no wall particles"
    );
    let (v, r) = advance_checked(&mut run, fill, &format!("{name} fill"));
    assert!(r <= POUR_OVERLAP_FRACTION, "{name} fill: overlap ratio {r}");
    eprintln!("{name} fill: {fill} steps, {n_fixed} wall particles, max speed {v:.3}, max overlap ratio {r:.3}");

    run.end_stage_now().expect("shear starts");
    assert_eq!(run.stage, Stage::Shear);
    assert_eq!(run.stage_time(), 0.0, "the shear stage starts at t = 0");
    let (v, r) = advance_checked(&mut run, shear, &format!("{name} shear"));
    eprintln!("{name} shear: {shear} steps, max speed {v:.3}, max overlap ratio {r:.3}");
    assert!(
        v < 2.0 * v_fall,
        "{name} shear: speed {v}, free fall {v_fall}"
    );
}

#[test]
fn smoke_preset_starts_every_stage() {
    take_preset_through_stages(Preset::Smoke, 4000, 2000, 2000);
}

#[test]
fn quick_preset_starts_every_stage() {
    take_preset_through_stages(Preset::Quick, 4000, 2000, 2000);
}

/// The paper preset stopped at step 1817 of its walls stage (an impact at
/// the bottom of the 54 d column); 3000 steps take it well past that.
#[test]
fn paper_preset_starts_every_stage() {
    take_preset_through_stages(Preset::Paper, 3000, 1500, 1500);
}
