//! `granum run` and `granum preset`.

use crate::args::{Mu, PresetArgs, RunArgs, StopStage};
use crate::progress::Progress;
use anyhow::{bail, Context, Result};
use granum_io::scenario::preset_toml;
use granum_run::cell::Stage;
use granum_run::engine::Ranks;
use granum_run::run::RunOptions;
use granum_study::point::{RunTarget, ScenarioSource};

/// `granum preset NAME`.
pub fn preset(a: PresetArgs) -> Result<()> {
    print!("{}", preset_toml(a.name.cell()));
    Ok(())
}

/// `granum run`: on this process, or on every rank of an MPI launch (the
/// cell split over them; rank 0 reports and writes).
pub fn run(a: RunArgs) -> Result<()> {
    let ranks = crate::ranks::detect()?;
    let result = run_on(a, ranks.clone());
    if let (Err(e), Ranks::Many(c)) = (&result, &ranks) {
        // the others may be waiting for this rank in a collective
        eprintln!("granum: rank {} of {}: {e:#}", c.rank(), c.size());
        c.abort(1);
    }
    result
}

fn run_on(a: RunArgs, ranks: Ranks) -> Result<()> {
    let writes = ranks.writes();
    let source = match (a.scenario, a.preset) {
        (Some(f), _) => Some(ScenarioSource::File(f)),
        (None, Some(p)) => Some(ScenarioSource::Preset(p.cell())),
        (None, None) => None,
    };
    let mut target = match (a.resume, source) {
        (Some(dir), _) => RunTarget::resume(&dir)?,
        (None, Some(s)) => {
            let t = RunTarget::new(&s, a.out)?;
            if t.continued && writes {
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
    let (rank, size) = ranks.rank();
    let mut prog = Progress::new(&target.scenario.name);
    let mut cb = |p: &granum_run::run::ProgressInfo| prog.show(p);
    let mut note = |m: &str| eprintln!("{m}");
    if size > 1 && writes {
        eprintln!(
            "{size} ranks x {} thread(s): the cell is split into {size} slabs along y (each stage's, balanced by particle count)",
            a.threads
        );
    }
    let opts = RunOptions {
        threads: a.threads,
        progress: writes.then_some(&mut cb as &mut dyn FnMut(&granum_run::run::ProgressInfo)),
        notice: writes.then_some(&mut note as &mut dyn FnMut(&str)),
        until,
        from: a.from,
        stage_steps: a.stage_steps,
        ranks,
        ..Default::default()
    };
    let metrics = granum_study::point::run_point(&dir, &target.scenario, opts)
        .with_context(|| format!("run in {}", dir.display()))?;
    if rank > 0 {
        return Ok(());
    }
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
    if s.ranks > 1 {
        eprintln!(
            "{} ranks x {} thread(s); the shear stage split with imbalance {:.4} (largest rank / mean)",
            s.ranks, s.threads, s.rank_imbalance
        );
    }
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
