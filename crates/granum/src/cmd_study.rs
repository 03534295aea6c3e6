//! `granum study` and `granum run-point`: the parameter study of docs/study.md,
//! its steps in `granum_study::study`, its report in `granum_study::report`.

use crate::args::{RunPointArgs, SchedulerKind, StudyArgs};
use anyhow::{Context, Result};
use granum_campaign::{Campaign, Plan, Preset};
use granum_study::layout::Split;
use granum_study::lock::DirLock;
use granum_study::report::Design;
use granum_study::scheduler::{Batch, Local, PointCommand, RunReport, Scheduler};
use granum_study::study::{self, PointJob, SlurmOptions, SlurmRequest};
use granum_study::study_record::StudyRecord;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Says so when a lock was taken over from a process that ended without releasing it.
fn note_stale(lock: &DirLock) {
    if let Some(old) = lock.replaced() {
        eprintln!(
            "taking over a stale lock of {} ({}): that process has ended",
            old.describe(),
            lock.path().display()
        );
    }
}

/// `granum run-point DIR --preset P`: one point of a study (used by the schedulers).
pub fn run_point(a: RunPointArgs) -> Result<()> {
    let ranks = crate::ranks::detect()?;
    let result = run_point_on(a, ranks.clone());
    if let (Err(e), granum_run::engine::Ranks::Many(c)) = (&result, &ranks) {
        eprintln!("granum: rank {} of {}: {e:#}", c.rank(), c.size());
        c.abort(1);
    }
    result
}

fn run_point_on(a: RunPointArgs, ranks: granum_run::engine::Ranks) -> Result<()> {
    let job = PointJob::load(&a.dir, a.preset.study())?;
    // rank 0 holds the point's lock for all of them
    let lock = if ranks.writes() {
        let lock = job.lock()?;
        note_stale(&lock);
        Some(lock)
    } else {
        None
    };
    let mut prog = crate::progress::Progress::new(&job.params.dir);
    let mut cb = |p: &granum_run::run::ProgressInfo| prog.show(p);
    let mut note = |m: &str| eprintln!("{m}");
    let writes = ranks.writes();
    let (_, size) = ranks.rank();
    if size > 1 && writes {
        eprintln!(
            "{size} ranks x {} thread(s): the cell is split into {size} slabs along y",
            a.threads
        );
    }
    let m = job.run(
        lock.as_ref(),
        a.threads,
        writes.then_some(&mut cb as &mut dyn FnMut(&granum_run::run::ProgressInfo)),
        writes.then_some(&mut note as &mut dyn FnMut(&str)),
        None,
        ranks,
    )?;
    if !writes {
        return Ok(());
    }
    prog.finish();
    if let Some(m) = m {
        eprintln!(
            "{}: S/d = {:.3} ± {:.3}, peak sqrt(K2)/p (away from the walls) = {:.4} ± {:.4}",
            job.params.dir,
            m.s_over_d.value,
            m.s_over_d.stderr.unwrap_or(f64::NAN),
            m.skew_max_inner.map_or(f64::NAN, |e| e.value),
            m.skew_max_inner.and_then(|e| e.stderr).unwrap_or(f64::NAN)
        );
    }
    Ok(())
}

/// This executable, for the commands handed to the schedulers.
fn granum_exe() -> Result<PathBuf> {
    std::env::current_exe().context("locating the granum executable")
}

/// `granum run-point {dir} --preset P --threads N`.
fn point_command(preset: Preset, threads: usize) -> Result<PointCommand> {
    Ok(PointCommand::new(
        granum_exe()?,
        [
            "run-point".to_string(),
            "{dir}".to_string(),
            "--preset".to_string(),
            preset.name().to_string(),
            "--threads".to_string(),
            threads.to_string(),
        ],
    ))
}

/// `granum study --preset P --out OUT --collect`, with OUT absolute.
fn collect_command(preset: Preset, out: &Path) -> Result<PointCommand> {
    let out = std::path::absolute(out).with_context(|| format!("{}", out.display()))?;
    Ok(PointCommand::new(
        granum_exe()?,
        [
            "study".to_string(),
            "--preset".into(),
            preset.name().into(),
            "--out".into(),
            out.to_string_lossy().into_owned(),
            "--collect".into(),
        ],
    ))
}

/// Sizes the SLURM request and says what it asks for.
fn slurm_request(a: &StudyArgs, preset: Preset, out: &Path) -> Result<SlurmRequest> {
    let o = SlurmOptions {
        threads: a.threads,
        time: a.slurm_time.clone(),
        mem: a.slurm_mem.clone(),
        speed: a.slurm_speed,
        partition: a.slurm_partition.clone(),
        account: a.slurm_account.clone(),
        ranks: a.ranks,
        srun_mpi: a.slurm_mpi.clone(),
    };
    let r = study::slurm_request(preset, &o, collect_command(preset, out)?)?;
    if let (true, Some(v)) = (r.speed_measured, r.speed) {
        eprintln!(
            "measured engine speed at {} thread(s): {v:.3e} particle-steps/s \
             (give --slurm-speed to use another)",
            r.threads
        );
    }
    if r.slurm.ranks > 1 {
        eprintln!(
            "each point on {} MPI ranks (srun --mpi={}) of {} CPU(s) each; memory for a copy of the cell per rank, time as for one rank",
            r.slurm.ranks, r.slurm.srun_mpi, r.threads
        );
    }
    eprintln!(
        "per task: {} CPU(s), {}, {} (at most {:.3e} particle-steps; \
         time = work / speed x {} CG x {} margin, memory = estimate x {} margin)",
        r.threads,
        r.slurm.mem,
        r.slurm.time_limit,
        r.size.particle_steps,
        granum_study::sizing::CG_OVERHEAD,
        granum_study::sizing::TIME_MARGIN,
        granum_study::sizing::MEM_MARGIN
    );
    Ok(r)
}

/// `granum study`.
pub fn study(a: StudyArgs) -> Result<ExitCode> {
    if let Some(dir) = &a.status {
        return status(dir, a.json);
    }
    if a.ranks > 1 && a.scheduler != SchedulerKind::Slurm {
        anyhow::bail!(
            "--ranks {} needs --scheduler slurm (on one machine, run a point with `mpirun -n {} granum run ...`)",
            a.ranks,
            a.ranks
        );
    }
    if a.ranks > 1 && !cfg!(feature = "mpi") {
        anyhow::bail!(
            "--ranks {} needs a granum built with MPI: `cargo build --release -p granum --features mpi` (scripts/install-mpi.sh installs Open MPI)",
            a.ranks
        );
    }
    let preset = a.preset.study();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("study-{preset}")));
    let plan = Plan::new(preset);
    let campaigns: Vec<Campaign> = a.campaigns.iter().map(|c| c.campaign()).collect();
    let selected = study::select(&plan, &a.points, &campaigns)?;
    if a.dry_run {
        print!("{}", plan.describe());
        if selected.len() < plan.distinct_count() {
            println!(
                "selected: {} of {} distinct points: {}",
                selected.len(),
                plan.distinct_count(),
                selected.join(", ")
            );
        }
        if a.scheduler == SchedulerKind::Slurm {
            let r = slurm_request(&a, preset, &out)?;
            let cmd = PointCommand::new(granum_exe()?, ["run-point", "{dir}"]);
            print!("{}", r.slurm.preview(selected.len(), &out, &cmd)?);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let lock = study::lock_study(&out)?;
    note_stale(&lock);
    let replicas = a.replicas.max(1);
    let split = match a.scheduler {
        SchedulerKind::Local => {
            let n_runs = selected.len() * replicas as usize;
            let split = study::local_split(preset, n_runs, a.jobs, a.threads);
            if !a.collect {
                eprintln!(
                    "running {} point(s) at a time on {} thread(s) each ({}; --jobs / --threads override)",
                    split.jobs, split.threads, split.why
                );
            }
            split
        }
        SchedulerKind::Slurm => study::slurm_split(a.threads),
    };
    study::write_point_dirs(&plan, &out, replicas, a.shared_bed)?;
    if a.shared_bed && !a.collect {
        study::prepare_shared_beds(&out, preset, replicas, split.threads, &mut |bed| {
            eprintln!("making the shared bed {} (walls and fill)", bed.display())
        })?;
    }
    let mut record = StudyRecord::open(&out, preset.name())?;
    if !a.collect {
        record.select(&selected);
        record.write(&out)?;
    }
    let t0 = std::time::Instant::now();
    if !a.collect {
        let pending = study::pending_points(&plan, &out, replicas, &selected);
        eprintln!(
            "study {preset}: {} named points, {} distinct, {} selected, {} to run",
            plan.named_count(),
            plan.distinct_count(),
            selected.len(),
            pending.len()
        );
        if !pending.is_empty() && !run_pending(&a, preset, &out, pending, &split, &mut record)? {
            return Ok(ExitCode::SUCCESS);
        }
    }
    let design = Design {
        replicas,
        shared_bed: a.shared_bed,
    };
    let c = granum_study::report::collect(&out, preset, &plan, design)?;
    let files = granum_plot::render_all(&out, &c.report)?;
    let report = files
        .iter()
        .find(|f| f.ends_with("report.html"))
        .cloned()
        .unwrap_or_else(|| out.join("report.html"));
    eprintln!(
        "study {preset}: {} of {} named points have results ({:.0} s); table {}, report {}",
        c.with_results(),
        c.rows.len(),
        t0.elapsed().as_secs_f64(),
        c.table.display(),
        report.display()
    );
    drop(lock);
    Ok(ExitCode::SUCCESS)
}

/// Runs (local) or submits (SLURM) the pending points; false when the study
/// goes on elsewhere (submitted, or to be submitted by hand) and there is
/// nothing to collect now.
fn run_pending(
    a: &StudyArgs,
    preset: Preset,
    out: &Path,
    pending: Vec<PathBuf>,
    split: &Split,
    record: &mut StudyRecord,
) -> Result<bool> {
    let names = study::dir_names(&pending);
    let batch = Batch::new(out, pending, point_command(preset, split.threads)?);
    let mut show = |p: &granum_study::scheduler::Progress| eprintln!("{}", p.line());
    let (report, request) = match a.scheduler {
        SchedulerKind::Local => (Local { jobs: split.jobs }.run(&batch, &mut show)?, None),
        SchedulerKind::Slurm => {
            let r = slurm_request(a, preset, out)?;
            (r.slurm.run(&batch, &mut show)?, Some(r))
        }
    };
    match report {
        RunReport::Completed { outcomes } => {
            let failed: Vec<_> = outcomes.iter().filter(|o| !o.succeeded()).collect();
            for f in &failed {
                eprintln!(
                    "point failed: {} (see {}/point.log)",
                    f.dir.display(),
                    f.dir.display()
                );
            }
            if !failed.is_empty() {
                eprintln!(
                    "{} of {} points failed; the table and figures show the rest",
                    failed.len(),
                    outcomes.len()
                );
            }
            Ok(true)
        }
        RunReport::Submitted {
            job_id,
            n_tasks,
            collect_job,
            ..
        } => {
            let r = request.expect("a SLURM submission has its request");
            record
                .submissions
                .push(r.submission(&job_id, collect_job.as_deref(), names));
            record.write(out)?;
            println!("submitted SLURM job array {job_id} with {n_tasks} tasks");
            match collect_job {
                Some(c) => println!(
                    "collect job {c} builds the table, fit and report when the array has ended"
                ),
                None => println!(
                    "when it has finished run:\n    granum study --preset {preset} --out {} --collect",
                    out.display()
                ),
            }
            println!(
                "follow it with:\n    granum study --status {}",
                out.display()
            );
            Ok(false)
        }
        RunReport::Manual { instructions, .. } => {
            println!("{instructions}");
            Ok(false)
        }
    }
}

/// `granum study --status DIR`: every point's state and a summary (as JSON with
/// `json`); exit code 0 only when every selected point is done, else 3.
fn status(dir: &Path, json: bool) -> Result<ExitCode> {
    let st = study::status(dir)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&st)?);
    } else {
        print!("{}", st.to_text());
    }
    Ok(if st.all_done() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(3)
    })
}
