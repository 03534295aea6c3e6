//! `granum run` and `granum preset`.

use crate::args::{Mu, PresetArgs, RunArgs, StopStage};
use crate::progress::Progress;
use anyhow::{bail, Context, Result};
use granum_io::scenario::preset_toml;
use granum_run::cell::Stage;
use granum_run::run::RunOptions;
use granum_study::point::{RunTarget, ScenarioSource};

/// `granum preset NAME`.
pub fn preset(a: PresetArgs) -> Result<()> {
    print!("{}", preset_toml(a.name.cell()));
    Ok(())
}

/// `granum run`.
pub fn run(a: RunArgs) -> Result<()> {
    let source = match (a.scenario, a.preset) {
        (Some(f), _) => Some(ScenarioSource::File(f)),
        (None, Some(p)) => Some(ScenarioSource::Preset(p.cell())),
        (None, None) => None,
    };
    let mut target = match (a.resume, source) {
        (Some(dir), _) => RunTarget::resume(&dir)?,
        (None, Some(s)) => {
            let t = RunTarget::new(&s, a.out)?;
            if t.continued {
                eprintln!("continuing the run in {}", t.dir.display());
            }
            t
        }
        (None, None) => bail!("give a scenario file or --preset smoke|quick|paper"),
    };
    if let Some(Mu(mu)) = a.mu {
        target.set_friction(mu)?;
    }
    let until = a.until.map(StopStage::stage);
    let dir = target.dir.clone();
    let mut prog = Progress::new(&target.scenario.name);
    let mut cb = |p: &granum_run::run::ProgressInfo| prog.show(p);
    let mut note = |m: &str| eprintln!("{m}");
    let opts = RunOptions {
        threads: a.threads,
        progress: Some(&mut cb),
        notice: Some(&mut note),
        until,
        from: a.from,
        ..Default::default()
    };
    let metrics = granum_study::point::run_point(&dir, &target.scenario, opts)
        .with_context(|| format!("run in {}", dir.display()))?;
    prog.finish();
    if !granum_run::run::is_finished(&dir) {
        eprintln!(
            "stopped after the {} stage; its state is {} (continue with `granum run --resume {}`, \
             or start other runs from it with --from)",
            until.map(|s| s.name()).unwrap_or("current"),
            granum_run::run::stage_file(&dir, until.unwrap_or(Stage::Fill)).display(),
            dir.display()
        );
        return Ok(());
    }
    let s = granum_run::run::read_summary(&dir)?;
    eprintln!(
        "done: {} free + {} fixed particles ({} taken out of the rough walls), bed height {:.2} d, {:.1} s wall time, {:.3e} particle-steps/s, digest {}",
        s.n_free, s.n_fixed, s.removed_from_walls, s.bed_height, s.wall_seconds, s.particle_steps_per_second, s.state_digest
    );
    if let Some(m) = metrics {
        eprintln!(
            "S/d = {:.3} ± {:.3}, peak sqrt(K2)/p (away from the walls) = {:.4} ± {:.4}, steady: {}",
            m.s_over_d.value,
            m.s_over_d.stderr.unwrap_or(f64::NAN),
            m.skew_max_inner.map_or(f64::NAN, |e| e.value),
            m.skew_max_inner.and_then(|e| e.stderr).unwrap_or(f64::NAN),
            m.steady.as_ref().map(|d| d.summary()).unwrap_or_default()
        );
    }
    eprintln!(
        "results in {} (metrics.json, profiles.csv, fields, timeseries.csv)",
        dir.display()
    );
    Ok(())
}
