//! `granum bench ranks`: one cell stepped on the ranks of an MPI launch (or
//! on this process), timed, with the decomposition's counts and the digest.

use crate::args::{BalanceArg, DecompositionBenchArgs, RanksBenchArgs};
use anyhow::{Context, Result};
use granum_io::lammps::LammpsData;
use granum_run::checkpoint::state_digest;
use granum_run::engine::{Engine, Ranks};
use granum_run::reference::{reference_simulation, BenchModel, KernelChoice};
use std::time::Instant;

/// `granum bench ranks`.
pub fn bench_ranks(a: RanksBenchArgs) -> Result<()> {
    let ranks = crate::ranks::detect()?;
    let result = measure(&a, &ranks);
    if let (Err(e), Ranks::Many(c)) = (&result, &ranks) {
        eprintln!("granum: rank {} of {}: {e:#}", c.rank(), c.size());
        c.abort(1);
    }
    result
}

/// The simulation of a stage file or of the reference case, as one process
/// would step it, and what it is.
fn one_process(
    from: &Option<std::path::PathBuf>,
    lammps_data: &Option<std::path::PathBuf>,
    threads: usize,
) -> Result<(String, granum_dem::Simulation)> {
    Ok(match (from, lammps_data) {
        (Some(f), _) => {
            let (_, run) = granum_run::run::read_state(f, threads)
                .with_context(|| format!("reading {}", f.display()))?;
            let Engine::One(sim) = run.sim else {
                unreachable!("read on one process")
            };
            (f.display().to_string(), sim)
        }
        (None, Some(d)) => {
            let data = LammpsData::read(d).with_context(|| format!("reading {}", d.display()))?;
            let sim =
                reference_simulation(&data, BenchModel::Full, threads, true, KernelChoice::Avx512)?;
            (d.display().to_string(), sim)
        }
        (None, None) => unreachable!("clap requires one"),
    })
}

/// `granum bench decomposition`.
pub fn decomposition(a: DecompositionBenchArgs) -> Result<()> {
    let (what, one) = one_process(&a.from, &a.lammps_data, 1)?;
    let (cfg, state) = (one.config().clone(), one.state());
    let n = state.particles.len();
    let contacts = state.pair_history.len() + state.wall_history.len();
    println!(
        "{what}: {n} particles, {contacts} contacts ({:.2} per particle), slabs along y, counted",
        contacts as f64 / n.max(1) as f64
    );
    println!(
        "{:>5} {:>9} {:>6} {:>9} {:>7} {:>10} {:>10} {:>11} {:>10}  slab / depth",
        "ranks",
        "owned",
        "imbal",
        "ghosts",
        "ghost%",
        "sent B/st",
        "max B/st",
        "engine MiB",
        "view MiB"
    );
    let mib = |b: usize| b as f64 / (1024.0 * 1024.0);
    for &r in &a.ranks {
        let p = granum_dist::plan::plan(&cfg, &state, one.species(), one.walls(), 1, r.max(1))?;
        let rk = &p.ranks;
        let mean = |f: &dyn Fn(&granum_dist::plan::RankPlan) -> usize| {
            rk.iter().map(f).sum::<usize>() as f64 / rk.len() as f64
        };
        let max =
            |f: &dyn Fn(&granum_dist::plan::RankPlan) -> usize| rk.iter().map(f).max().unwrap_or(0);
        let owned = mean(&|x| x.owned);
        let ghosts = mean(&|x| x.ghosts);
        let wmin = p.widths.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{r:>5} {owned:>9.0} {:>6.3} {ghosts:>9.0} {:>6.1}% {:>10.0} {:>10} {:>11.1} {:>10.1}  {:.2} / {:.2}",
            max(&|x| x.owned) as f64 / owned.max(1.0),
            100.0 * ghosts / owned.max(1.0),
            mean(&|x| x.refresh_bytes),
            max(&|x| x.refresh_bytes),
            mib(max(&|x| x.engine_bytes)),
            mib(p.view_bytes),
            wmin,
            p.depth
        );
    }
    Ok(())
}

fn measure(a: &RanksBenchArgs, ranks: &Ranks) -> Result<()> {
    // the state as one process would step it, on every rank alike
    let (what, one) = one_process(&a.from, &a.lammps_data, a.threads)?;
    let (cfg, state, species, walls) = (
        one.config().clone(),
        one.state(),
        one.species().clone(),
        one.walls().to_vec(),
    );
    drop(one);
    let n = state.particles.len();
    let (rank, size) = ranks.rank();
    let mut engine = Engine::from_state(ranks, cfg, state, species, walls)?;
    if let Engine::Many(c) = &mut engine {
        c.set_time_balance((a.balance == BalanceArg::Time).then(granum_dist::TimeBalance::default));
    }
    let t0 = Instant::now();
    let mut left = a.steps;
    let mut since_sync = 0;
    while left > 0 {
        let k = left.min(a.chunk);
        engine.run(k)?;
        left -= k;
        since_sync += k;
        if since_sync >= a.sync_every {
            // what a run does for a time-series row: the gather (ranks)
            // and the diagnostics (every engine)
            engine.sync_rows()?;
            std::hint::black_box(engine.diagnostics());
            since_sync = 0;
        }
    }
    engine.sync()?;
    let secs = t0.elapsed().as_secs_f64();
    let digest = state_digest(&engine.state());
    let counts = match &engine {
        Engine::Many(c) => Some((
            c.dist().all_counts()?,
            c.dist().migrations(),
            c.dist().rebalances(),
        )),
        Engine::One(_) => None,
    };
    let t = engine.timings();
    let (exchange, migrating) = match &engine {
        Engine::Many(c) => c.dist().exchange_seconds(),
        Engine::One(_) => (0.0, 0.0),
    };
    let rest = secs - t.forces - t.integrate - t.neighbor - exchange - t.checks;
    let mine = [t.forces, t.integrate, t.neighbor, migrating, exchange, rest];
    // every rank's breakdown, printed by rank 0 (a collective: all call it)
    let breakdowns: Vec<[f64; 6]> = match &engine {
        Engine::Many(c) => {
            let bytes: Vec<u8> = mine.iter().flat_map(|v| v.to_le_bytes()).collect();
            c.dist()
                .comm()
                .all_gather(&bytes)
                .map_err(|e| anyhow::anyhow!("gathering the ranks' timings: {e}"))?
                .iter()
                .map(|b| {
                    let mut v = [0.0; 6];
                    for (i, c) in b.chunks_exact(8).take(6).enumerate() {
                        v[i] = f64::from_le_bytes(c.try_into().expect("8 bytes"));
                    }
                    v
                })
                .collect()
        }
        Engine::One(_) => vec![mine],
    };
    if rank > 0 {
        return Ok(());
    }
    println!(
        "{size} rank(s) x {} thread(s): {n} particles, {} steps in {secs:.2} s: {:.3e} particle-steps/s; digest {digest:016x}; {what}",
        a.threads,
        a.steps,
        (n as f64) * (a.steps as f64) / secs
    );
    for (r, [forces, drift, lists, migr, exch, rest]) in breakdowns.iter().enumerate() {
        println!(
            "  rank {r}: forces {forces:.2} s, drift {drift:.2} s, list builds {lists:.2} s (migrations {migr:.2} s of them), exchange {exch:.2} s, rest {rest:.2} s"
        );
    }
    if let Some((c, migrations, rebalances)) = counts {
        let owned: Vec<usize> = c.iter().map(|c| c.owned).collect();
        let mean = n as f64 / size as f64;
        let max = owned.iter().copied().max().unwrap_or(0) as f64;
        println!(
            "  owned per rank {owned:?} (imbalance {:.3}), ghosts {:?}, refresh bytes per step {:?}, {migrations} migrations ({rebalances} of them to cut the slabs by speed)",
            max / mean,
            c.iter().map(|c| c.ghosts).collect::<Vec<_>>(),
            c.iter().map(|c| c.refresh_bytes).collect::<Vec<_>>(),
        );
    }
    Ok(())
}
