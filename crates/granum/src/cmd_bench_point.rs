//! `granum bench point`: a real study point, timed stage by stage through the
//! same code path as `granum run` (CG sampling, time series and checkpoints
//! at the preset's cadence), with the projected wall time of a full point and
//! of the full study (`granum_study::bench`).

use crate::args::{Mu, PointBenchArgs};
use anyhow::Result;
use granum_run::run::StagePhases;
use granum_study::bench::{periodic_rate, PointBench};

fn fmt_secs(s: f64) -> String {
    if s >= 3600.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 60.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{s:.1} s")
    }
}

/// `granum bench point`.
pub fn bench_point(a: PointBenchArgs) -> Result<()> {
    let Mu(mu) = a.mu;
    let mut scenario = a.preset.cell().scenario();
    granum_study::point::set_friction(&mut scenario, mu)?;
    let bench = PointBench {
        preset: a.preset.study(),
        scenario,
        steps: a.steps,
        threads: a.threads,
        jobs: a.jobs,
        from: a.from,
        skin: a.skin,
    };
    println!(
        "bench point: preset {}, mu = {:?}, {} steps per stage, {} job(s) x {} thread(s), skin {}{}",
        bench.preset,
        mu,
        bench.steps,
        bench.jobs,
        bench.threads,
        bench.skin.map_or("default".to_string(), |s| s.to_string()),
        bench
            .from
            .as_ref()
            .map(|f| format!(", from {}", f.display()))
            .unwrap_or_default()
    );
    let results = bench.run()?;
    let mut point_seconds = Vec::new();
    for (j, r) in results.iter().enumerate() {
        println!("job {}: {:.1} s", j + 1, r.wall);
        let mut projected = 0.0;
        let mut shear_rate = None;
        for st in &r.phases.stages {
            let total = st.total().max(1e-12);
            let rate = st.particle_steps / total;
            let pct = |v: f64| 100.0 * v / total;
            let StagePhases {
                engine,
                cg,
                timeseries,
                checkpoints,
                snapshots,
                ..
            } = *st;
            println!(
                "  {:<6} {:>6} steps, {:>6.0} particles: {:.3e} particle-steps/s (engine alone {:.3e}); \
                 time: engine {:.1}%, CG {:.1}%, time series {:.1}%, checkpoints {:.1}%, snapshots {:.1}%",
                st.stage,
                st.steps,
                st.particle_steps / st.steps.max(1) as f64,
                rate,
                st.particle_steps / engine.max(1e-12),
                pct(engine),
                pct(cg),
                pct(timeseries),
                pct(checkpoints),
                pct(snapshots)
            );
            if st.stage == "shear" && st.n_samples == 0 {
                println!(
                    "  (no CG sample in {} steps: one is taken every {} time units; raise --steps to time it)",
                    st.steps, bench.scenario.cg.sample_every
                );
            }
            println!(
                "    neighbour lists: {} builds (one per {:.1} steps), {:.1}% of the engine's time",
                st.rebuilds,
                st.steps as f64 / st.rebuilds.max(1) as f64,
                100.0 * st.list / engine.max(1e-12)
            );
            let p = bench.project(st);
            println!(
                "    full stage: {:.0} steps, {:.0} checkpoints ({:.2} s each), {:.0} CG samples ({:.3} s each): {}",
                p.full_steps,
                p.checkpoints,
                p.per_checkpoint,
                p.cg_samples,
                p.per_cg_sample,
                fmt_secs(p.seconds)
            );
            projected += p.seconds;
            if st.stage == "shear" {
                shear_rate = Some(periodic_rate(st));
            }
        }
        if let Some(sr) = shear_rate {
            for st in r.phases.stages.iter().filter(|s| s.stage != "shear") {
                println!(
                    "  {} / shear speed (stepping, time series, CG): {:.0}%",
                    st.stage,
                    100.0 * periodic_rate(st) / sr
                );
            }
        }
        println!("  projected full point: {}", fmt_secs(projected));
        point_seconds.push(projected);
    }
    let mean = point_seconds.iter().sum::<f64>() / point_seconds.len() as f64;
    let n = bench.study_points();
    let waves = n.div_ceil(bench.jobs);
    println!(
        "projected: {} per point with {} job(s) x {} thread(s) side by side; {} distinct points -> \
         the study in {} ({:.2} points per hour)",
        fmt_secs(mean),
        bench.jobs,
        bench.threads,
        n,
        fmt_secs(mean * waves as f64),
        3600.0 * bench.jobs as f64 / mean.max(1e-9)
    );
    Ok(())
}
