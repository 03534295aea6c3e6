//! The smoke preset end to end, with its physics checked, and
//! kill-and-resume bit-identity.

use granum_io::scenario::{Preset, Scenario};
use granum_run::run::{read_summary, run_cell, NoSampler, RunOptions, RunOutcome};

fn smoke(shear_time: f64) -> Scenario {
    let mut s = Preset::Smoke.scenario();
    s.stages.shear_time = shear_time;
    s.output.checkpoint_every = 10.0;
    s
}

/// The cell state in `dir`'s current checkpoint.
fn checkpoint_state(dir: &std::path::Path) -> granum_run::cell::CellState {
    let bytes = granum_io::container::read(
        &dir.join("checkpoint.bin"),
        granum_run::run::CHECKPOINT_KIND,
        &[granum_run::run::CHECKPOINT_VERSION],
    )
    .unwrap();
    let mut d = granum_io::container::Decoder::new(&bytes);
    let _ = d.get_str().unwrap();
    granum_run::checkpoint::decode_cell_state(&mut d).unwrap()
}

#[test]
fn smoke_preset_end_to_end_physics() {
    let dir = tempfile::tempdir().unwrap();
    let scn = Preset::Smoke.scenario();
    let out = run_cell(dir.path(), &scn, &mut NoSampler, RunOptions::default()).unwrap();
    let RunOutcome::Finished(sum) = out else {
        panic!("run did not finish")
    };
    // the final state, from the last checkpoint
    let spec = granum_run::run::cell_spec(&scn, 1);
    let st = checkpoint_state(dir.path());
    let p = &st.sim.particles;
    let (hw, v) = (0.5 * spec.width, spec.wall_velocity);

    // wall particles move with the prescribed velocity, sign by side
    let mut n_fixed = 0;
    for k in 0..p.len() {
        if p.kind[k] == granum_dem::Kind::Fixed {
            n_fixed += 1;
            let want = if p.pos[k].x > 0.0 { v } else { -v };
            assert_eq!(p.vel[k].y, want, "fixed particle {} velocity", p.id[k]);
            assert_eq!(p.vel[k].x, 0.0);
            assert_eq!(p.omega[k].length(), 0.0);
        }
    }
    assert_eq!(n_fixed, sum.n_fixed);
    assert!(n_fixed > 50, "rough walls too thin: {n_fixed}");
    // run.json names the binary's commit (a git hash, or "unknown" outside
    // a checkout) and the processor
    let c = sum.build_commit.trim_end_matches("+dirty");
    assert!(
        c == "unknown" || (c.len() == 12 && c.chars().all(|ch| ch.is_ascii_hexdigit())),
        "build commit {:?}",
        sum.build_commit
    );
    assert!(sum.cpu.contains("logical cores"), "cpu {:?}", sum.cpu);

    // flow next to the right wall moves +y, next to the left wall -y
    let mean_vy = |sel: &dyn Fn(f64) -> bool| {
        let (mut s, mut n) = (0.0, 0);
        for k in 0..p.len() {
            if p.kind[k] == granum_dem::Kind::Free && sel(p.pos[k].x) && p.pos[k].z > 1.0 {
                s += p.vel[k].y;
                n += 1;
            }
        }
        assert!(n > 10, "too few particles near a wall: {n}");
        s / n as f64
    };
    let right = mean_vy(&|x| x > hw - 2.0);
    let left = mean_vy(&|x| x < -hw + 2.0);
    assert!(right > 0.3 * v, "right wall region mean v_y = {right}");
    assert!(left < -0.3 * v, "left wall region mean v_y = {left}");

    // no particle escapes; mass is conserved through the shear stage
    let mut mass = 0.0;
    let mut n_free = 0;
    for k in 0..p.len() {
        if p.kind[k] == granum_dem::Kind::Free {
            n_free += 1;
            mass += p.mass[k];
            let x = p.pos[k];
            assert!(x.x.abs() <= hw + 1.0 && x.z >= -1.0 && x.z < 3.0 * spec.height);
            assert!(x.y >= 0.0 && x.y < spec.length);
        }
    }
    assert_eq!(n_free + sum.removed_from_walls, spec.n_flow);
    let fill_end = sum.stages.iter().find(|s| s.stage == "fill").unwrap();
    let shear_end = sum.stages.iter().find(|s| s.stage == "shear").unwrap();
    // only particles trapped inside the rough walls are taken out (counted)
    assert!(shear_end.particles <= fill_end.particles);
    assert!(
        sum.removed_from_walls * 20 < spec.n_flow,
        "{} removed",
        sum.removed_from_walls
    );
    // mean mass of the distribution is 1: the sample mean of ~400 draws is within 3%
    assert!(
        (mass / n_free as f64 - 1.0).abs() < 0.03,
        "mean mass {}",
        mass / n_free as f64
    );

    // bed height from the particle volume at packing fractions 0.5..0.66
    let vol: f64 = (0..p.len())
        .filter(|&k| p.kind[k] == granum_dem::Kind::Free)
        .map(|k| 4.0 / 3.0 * std::f64::consts::PI * p.radius[k].powi(3))
        .sum();
    let area = spec.width * spec.length;
    let (h_lo, h_hi) = (vol / (0.66 * area), vol / (0.5 * area) + 1.0);
    assert!(
        sum.bed_height > h_lo && sum.bed_height < h_hi,
        "bed height {} outside [{h_lo}, {h_hi}]",
        sum.bed_height
    );
    assert_eq!(read_summary(dir.path()).unwrap(), sum);
}

#[test]
fn kill_and_resume_is_bit_identical() {
    let scn = smoke(40.0);
    let full = tempfile::tempdir().unwrap();
    let RunOutcome::Finished(a) =
        run_cell(full.path(), &scn, &mut NoSampler, RunOptions::default()).unwrap()
    else {
        panic!()
    };
    // interrupt after k checkpoints (walls, fill, then mid-shear), discard memory, resume
    for k in [1u64, 3, 4] {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            stop_after_checkpoints: Some(k),
            ..Default::default()
        };
        assert_eq!(
            run_cell(dir.path(), &scn, &mut NoSampler, opts).unwrap(),
            RunOutcome::Interrupted
        );
        // what `bench cell --from` steps: the saved state, restored as it is
        let saved = checkpoint_state(dir.path());
        let (own, restored) =
            granum_run::run::read_state(&dir.path().join("checkpoint.bin"), 2).unwrap();
        assert_eq!(own, scn, "the state's own scenario");
        assert_eq!(restored.stage, saved.stage);
        assert_eq!(
            granum_run::checkpoint::state_digest(&restored.sim.state()),
            granum_run::checkpoint::state_digest(&saved.sim),
            "read_state after checkpoint {k}"
        );
        let RunOutcome::Finished(b) =
            run_cell(dir.path(), &scn, &mut NoSampler, RunOptions::default()).unwrap()
        else {
            panic!()
        };
        assert_eq!(
            a.state_digest, b.state_digest,
            "after kill at checkpoint {k}"
        );
        assert_eq!(b.resumed, 1);
        let ta = std::fs::read_to_string(full.path().join("timeseries.csv")).unwrap();
        let tb = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
        assert_eq!(ta, tb, "time series differ after kill at checkpoint {k}");
    }
}

#[test]
fn a_cancelled_run_keeps_its_last_step_and_resumes_bit_identically() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let scn = smoke(40.0);
    let full = tempfile::tempdir().unwrap();
    let RunOutcome::Finished(a) =
        run_cell(full.path(), &scn, &mut NoSampler, RunOptions::default()).unwrap()
    else {
        panic!()
    };
    // stop from "outside" (here the progress callback) mid-shear, between
    // two regular checkpoints (every 10 time units)
    let dir = tempfile::tempdir().unwrap();
    let cancel = AtomicBool::new(false);
    let mut stopped_at = None;
    let mut cb = |p: &granum_run::run::ProgressInfo| {
        if p.stage == granum_run::cell::Stage::Shear && p.stage_time > 13.0 {
            stopped_at.get_or_insert(p.stage_time);
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let opts = RunOptions {
        progress: Some(&mut cb),
        // every chunk reported, so the stop lands mid-shear however fast
        // the machine is
        progress_interval: std::time::Duration::ZERO,
        cancel: Some(&cancel),
        ..Default::default()
    };
    assert_eq!(
        run_cell(dir.path(), &scn, &mut NoSampler, opts).unwrap(),
        RunOutcome::Interrupted
    );
    let t_stop = stopped_at.expect("the shear was reached");
    // the checkpoint holds the step it stopped at, not the last regular one
    let st = checkpoint_state(dir.path());
    assert!(
        st.sim.time >= 13.0 && st.sim.time <= t_stop + 1e-9,
        "checkpoint at t = {}, stop asked at {t_stop}",
        st.sim.time
    );
    let RunOutcome::Finished(b) =
        run_cell(dir.path(), &scn, &mut NoSampler, RunOptions::default()).unwrap()
    else {
        panic!()
    };
    assert_eq!(a.state_digest, b.state_digest);
    assert_eq!(b.resumed, 1);
    let ta = std::fs::read_to_string(full.path().join("timeseries.csv")).unwrap();
    let tb = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    assert_eq!(ta, tb);
}

#[test]
fn threads_do_not_change_the_result() {
    let scn = smoke(20.0);
    let mut digests = Vec::new();
    for threads in [1, 2] {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            threads,
            ..Default::default()
        };
        let RunOutcome::Finished(s) = run_cell(dir.path(), &scn, &mut NoSampler, opts).unwrap()
        else {
            panic!()
        };
        digests.push(s.state_digest);
    }
    assert_eq!(digests[0], digests[1]);
}

#[test]
fn shear_stage_starts_at_time_zero_and_lasts_shear_time() {
    let scn = smoke(20.0);
    let dir = tempfile::tempdir().unwrap();
    let RunOutcome::Finished(s) =
        run_cell(dir.path(), &scn, &mut NoSampler, RunOptions::default()).unwrap()
    else {
        panic!()
    };
    let shear = s.stages.iter().find(|r| r.stage == "shear").unwrap();
    let dt = s.dt;
    assert!(
        (shear.end_time - 20.0).abs() <= dt,
        "shear ended at {}",
        shear.end_time
    );
    assert_eq!(shear.steps, (20.0 / dt).round() as u64);
    let ts = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    let first_shear = ts.lines().find(|l| l.starts_with("shear,")).unwrap();
    let t: f64 = first_shear.split(',').nth(1).unwrap().parse().unwrap();
    assert!(t < 1.0 + dt, "first shear row at t = {t}");
    // a new run started from the finished state has nothing to run: it says so
    let again = tempfile::tempdir().unwrap();
    let from = dir.path().join("checkpoint.bin");
    let opts = RunOptions {
        from: Some(from.clone()),
        ..Default::default()
    };
    let err = run_cell(again.path(), &scn, &mut NoSampler, opts).unwrap_err();
    assert!(
        matches!(&err, granum_run::run::RunError::FromFinished { path } if *path == from),
        "{err}"
    );
    assert!(err.to_string().contains("finished run"), "{err}");
}

/// A checkpoint written by a version whose resolved scenario text differs
/// only in comments resumes; one of another scenario does not.
#[test]
fn a_checkpoint_matches_its_scenario_by_values_not_by_text() {
    use granum_run::run::same_scenario;
    let scn = smoke(40.0);
    let text = scn.resolved_toml();
    let commented: String = text
        .lines()
        .map(|l| format!("{l}\n# a comment of another version\n"))
        .collect();
    assert_ne!(text, commented);
    assert!(same_scenario(&text, &commented));
    let mut other = scn.clone();
    other.contact.mu_s = 0.25;
    assert!(!same_scenario(&text, &other.resolved_toml()));
    // and a run resumed with other values is refused
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        stop_after_checkpoints: Some(1),
        ..Default::default()
    };
    run_cell(dir.path(), &scn, &mut NoSampler, opts).unwrap();
    let err = run_cell(dir.path(), &other, &mut NoSampler, RunOptions::default())
        .expect_err("another scenario is refused")
        .to_string();
    assert!(err.contains("different scenario"), "{err}");
}

#[test]
fn the_phase_times_count_each_stages_list_builds() {
    let scn = smoke(5.0);
    let dir = tempfile::tempdir().unwrap();
    let mut phases = granum_run::run::PhaseTimes::default();
    let opts = RunOptions {
        phases: Some(&mut phases),
        ..Default::default()
    };
    run_cell(dir.path(), &scn, &mut NoSampler, opts).unwrap();
    let names: Vec<&str> = phases.stages.iter().map(|s| s.stage.as_str()).collect();
    assert_eq!(names, ["walls", "fill", "shear"]);
    for st in &phases.stages {
        // every stage builds its list at least once; its builds are part of
        // the engine's time
        assert!(st.rebuilds >= 1, "{}: {} builds", st.stage, st.rebuilds);
        assert!(
            st.rebuilds <= st.steps,
            "{}: {} builds",
            st.stage,
            st.rebuilds
        );
        assert!(
            st.list > 0.0 && st.list < st.engine,
            "{}: {} of {} s",
            st.stage,
            st.list,
            st.engine
        );
    }
    // the pours fall: they rebuild more often per step than the shear
    let per_step = |k: usize| phases.stages[k].rebuilds as f64 / phases.stages[k].steps as f64;
    assert!(
        per_step(0) > per_step(2),
        "walls {} shear {}",
        per_step(0),
        per_step(2)
    );
}

#[test]
fn bench_cell_from_a_state_takes_another_skin() {
    use granum_run::reference::KernelChoice;
    let scn = smoke(40.0);
    let dir = tempfile::tempdir().unwrap();
    // stop at the first checkpoint (the end of the walls stage): the fill's
    // particles are about to fall
    let opts = RunOptions {
        stop_after_checkpoints: Some(1),
        ..Default::default()
    };
    run_cell(dir.path(), &scn, &mut NoSampler, opts).unwrap();
    let state = dir.path().join("checkpoint.bin");
    let speed = |skin| {
        granum_run::bench::state_speed(&state, 1, 400, 0, KernelChoice::Lanes, skin).unwrap()
    };
    let (own, wide) = (speed(None), speed(Some(1.0)));
    assert!(own.list_builds >= 4, "{} builds", own.list_builds);
    assert!(
        wide.list_builds < own.list_builds,
        "skin 1.0: {} builds, the state's skin: {}",
        wide.list_builds,
        own.list_builds
    );
}

/// `stages.keep_trapped`: the particles that the default protocol takes out
/// of the rough walls stay in the run, and nothing before the shear changes.
#[test]
fn keep_trapped_keeps_every_flow_particle() {
    let removed = smoke(20.0);
    let mut kept = smoke(20.0);
    kept.stages.keep_trapped = true;
    let run = |scn: &Scenario| {
        let dir = tempfile::tempdir().unwrap();
        let RunOutcome::Finished(sum) =
            run_cell(dir.path(), scn, &mut NoSampler, RunOptions::default()).unwrap()
        else {
            panic!("run did not finish")
        };
        let ts = granum_run::timeseries::read(&dir.path().join("timeseries.csv")).unwrap();
        (sum, checkpoint_state(dir.path()), ts)
    };
    let (a, _, ts_a) = run(&removed);
    let (b, st, ts_b) = run(&kept);
    let spec = granum_run::run::cell_spec(&kept, 1);
    assert!(spec.keep_trapped);
    // the smoke bed traps some: otherwise this test would test nothing
    assert!(
        a.removed_from_walls > 0,
        "the smoke bed trapped no particle"
    );
    assert_eq!(a.n_free + a.removed_from_walls, spec.n_flow);
    assert_eq!(b.removed_from_walls, 0);
    assert_eq!(b.n_free, spec.n_flow);
    // the pours are the same run: the option acts from the end of the fill
    for stage in ["walls", "fill"] {
        let sa = a.stages.iter().find(|s| s.stage == stage).unwrap();
        let sb = b.stages.iter().find(|s| s.stage == stage).unwrap();
        assert_eq!(sa, sb, "stage {stage}");
    }
    // the count in run.json is that of the final state
    let hw = 0.5 * spec.width;
    let p = &st.sim.particles;
    let inside = (0..p.len())
        .filter(|&k| {
            p.kind[k] == granum_dem::Kind::Free && (p.pos[k].z < 0.0 || p.pos[k].x.abs() > hw)
        })
        .count();
    assert_eq!(b.in_walls_at_end, inside);
    assert_eq!(ts_b.last().unwrap().in_walls as usize, inside);
    // the time series counts them: some sit in the walls while they are kept
    let most = |ts: &[granum_run::timeseries::TimeseriesRow]| {
        ts.iter()
            .filter(|r| r.stage == "shear")
            .map(|r| r.in_walls)
            .max()
            .unwrap()
    };
    assert!(most(&ts_b) > 0, "no kept particle was ever in the walls");
    assert!(most(&ts_b) >= most(&ts_a));
    assert_ne!(a.state_digest, b.state_digest);
}
