//! `granum bench`: speed measurements (never part of the test suite).

use crate::args::{BenchCmd, CellBenchArgs, CgBenchArgs, EngineBenchArgs, IngestBenchArgs};
use anyhow::{Context, Result};
use granum_io::lammps::LammpsData;
use std::path::Path;

/// `granum bench ...`.
pub fn bench(cmd: BenchCmd) -> Result<()> {
    match cmd {
        BenchCmd::Engine(a) => engine(a),
        BenchCmd::Cg(a) => cg(a),
        BenchCmd::Point(a) => crate::cmd_bench_point::bench_point(a),
        BenchCmd::Cell(a) => cell(a),
        BenchCmd::Ingest(a) => ingest(a),
        BenchCmd::Ranks(a) => crate::cmd_bench_ranks::bench_ranks(a),
        BenchCmd::Decomposition(a) => crate::cmd_bench_ranks::decomposition(a),
    }
}

fn read_data(path: &Path) -> Result<LammpsData> {
    LammpsData::read(path).with_context(|| format!("reading {}", path.display()))
}

fn engine(a: EngineBenchArgs) -> Result<()> {
    println!(
        "engine benchmark: {} free particles, {} timed steps",
        a.particles, a.steps
    );
    let mut base = None;
    for t in a.threads {
        let mut sim = granum_dem::bench::engine_workload(a.particles, t, a.settle);
        let r = granum_dem::bench::time_steps(&mut sim, a.steps);
        let ratio = base.map(|b: f64| r.particle_steps_per_s / b);
        base.get_or_insert(r.particle_steps_per_s);
        println!(
            "threads {:>2}: {:.3e} particle-steps/s ({} particles, {:.2} s, {:.2} contacts per free particle, {} list builds){}",
            r.threads,
            r.particle_steps_per_s,
            r.particles,
            r.seconds,
            r.contacts_per_particle,
            r.neighbor_builds,
            ratio.map(|x| format!(", x{x:.2} vs first")).unwrap_or_default()
        );
    }
    Ok(())
}

fn cg(a: CgBenchArgs) -> Result<()> {
    let data = read_data(&a.lammps_data)?;
    let r = granum_run::bench::cg_overhead(&data, a.every, a.samples, a.threads)?;
    println!(
        "coarse graining on the fly: {:.1} ms per sample ({} particles, {} contacts, 50 x 50 XZ grid), \
         simulation {:.2} s per {} steps: overhead {:.2}% ({} thread(s))",
        1e3 * r.cg_per_sample,
        r.particles,
        r.contacts,
        r.sim_per_sample,
        a.every,
        100.0 * r.ratio(),
        a.threads
    );
    Ok(())
}

fn cell(a: CellBenchArgs) -> Result<()> {
    let model = a.model.model();
    let data = match &a.lammps_data {
        Some(p) => Some(read_data(p)?),
        None => None,
    };
    let what = match &a.from {
        Some(f) => format!("state {}", f.display()),
        None => format!("{model:?}"),
    };
    for &t in &a.threads {
        for k in &a.kernels {
            let r = match (&data, &a.from) {
                (Some(data), _) => granum_run::bench::cell_speed(
                    data,
                    model,
                    t,
                    a.steps,
                    a.warmup,
                    !a.no_sort,
                    k.choice(),
                )?,
                (None, Some(f)) => {
                    granum_run::bench::state_speed(f, t, a.steps, a.warmup, k.choice(), a.skin)?
                }
                (None, None) => unreachable!("clap requires --lammps-data or --from"),
            };
            println!(
            "granum {} threads {} kernel {}: {:.3e} particle-steps/s ({} particles, {} steps, {:.2} s); \
             contacts per flow particle {:.3} ({} contacts, {} candidate pairs); time: pair forces {:.0}%, neighbour search {:.0}%, \
             integration {:.0}%, other {:.0}%; {} list builds; peak memory {:.0} bytes/particle",
            what,
            t,
            r.kernel,
            r.particle_steps_per_s(),
            r.particles,
            r.steps,
            r.seconds,
            r.contacts_per_flow_particle,
            r.contacts,
            r.candidate_pairs,
            r.pair_forces_pct,
            r.neighbour_pct,
            r.integrate_pct,
            r.other_pct(),
            r.list_builds,
            r.peak_bytes_per_particle
        );
        }
    }
    Ok(())
}

fn ingest(a: IngestBenchArgs) -> Result<()> {
    let data = read_data(&a.lammps_data)?;
    let tmp;
    let dir = match &a.dir {
        Some(d) => d.clone(),
        None => {
            tmp = tempfile::tempdir().context("creating a scratch directory")?;
            tmp.path().to_path_buf()
        }
    };
    eprintln!(
        "bench ingest: {} frames every {} steps after {} into {}",
        a.frames,
        a.every,
        a.warmup,
        dir.display()
    );
    let rates =
        granum_run::bench_ingest::ingest_rates(&data, a.frames, a.every, a.warmup, a.width, &dir)?;
    for r in rates {
        println!(
            "{:<8} {} frames, {:.3} s: {:.2} frames/s, {:.1} MB ({:.1} MB/s); largest difference to granum's own fields {:.2e} (relative, in {})",
            r.source,
            r.frames,
            r.seconds,
            r.frames_per_s(),
            r.bytes as f64 / 1e6,
            r.bytes as f64 / 1e6 / r.seconds.max(1e-12),
            r.max_rel_diff,
            r.worst_field
        );
    }
    Ok(())
}
