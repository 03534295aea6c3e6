//! `granum.study`: the parameter study (campaigns A-F) in this process, the
//! points run on worker threads, then the study table.
//!
//! The directory layout, the point parameters, the run order, the table and
//! the lock files are granum-study's and the command line's, so a study
//! started here can be continued, inspected (`granum study --status`) or
//! given its figures (`granum study --collect`) by the command line, and the
//! other way round. What this file holds beyond calls into granum-study
//! (the point's scenario, the shared bed with progress, the lock files)
//! mirrors the command line's glue of the same name.

use crate::runner::{eprint_py, run_workers, Ended, Hook, Reporter};
use granum_io::scenario::{Preset as CellPreset, Scenario};
use granum_study::campaign::{
    collect_rows_replicated, replica_dir, rows_to_csv, write_csv, Campaign, NamedPoint, Plan,
    PointParams, Preset, BED_DIR, STUDY_CSV,
};
use granum_study::cgrun::{CgSampler, CgSettings};
use granum_study::run::{run_cell, RunOptions};
use granum_study::rundir::RunDir;
use granum_study::study_record::StudyRecord;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

fn verr(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The scenario of a point: the cell preset with the point's friction and
/// name, and the replica's seed.
pub fn point_scenario(cell: CellPreset, params: &PointParams) -> Scenario {
    let mut s = cell.scenario();
    let f = params.friction();
    s.contact.mu_s = f.mu_s.as_f64();
    s.contact.mu_r = f.mu_r.as_f64();
    s.contact.mu_t = f.mu_t.as_f64();
    s.name = params.dir.clone();
    s.seed += u64::from(params.replica);
    s
}

/// The directory locks of the command line (OS file locks, released when
/// the holder ends), with the error as a message.
pub struct DirLock;

impl DirLock {
    /// Takes `dir/name` for `what`.
    pub fn take(
        dir: &Path,
        name: &str,
        what: &'static str,
    ) -> Result<granum_study::lock::DirLock, String> {
        granum_study::lock::DirLock::take(dir, name, what).map_err(|e| e.to_string())
    }
}

/// Makes the shared bed of a (replica) study directory, as the command line
/// does (the reference point's walls and fill with the replica's seed), with
/// progress and stop points.
fn make_shared_bed(
    dir: &Path,
    preset: &str,
    replica: u32,
    threads: usize,
    hook: &Hook,
) -> Result<(), String> {
    let cell = CellPreset::from_name(preset).map_err(|e| e.to_string())?;
    let bed = dir.join(BED_DIR);
    if RunDir::new(&bed)
        .stage_file(granum_study::cell::Stage::Fill)
        .is_file()
    {
        return Ok(());
    }
    let mut scn = cell.scenario();
    scn.contact.mu_s = 0.5;
    scn.contact.mu_r = 0.0;
    scn.contact.mu_t = 0.0;
    scn.seed += u64::from(replica);
    scn.name = format!("shared bed, replica {}", replica + 1);
    hook.note(format!(
        "making the shared bed {} (walls and fill)",
        bed.display()
    ));
    let mut sampler =
        CgSampler::new(CgSettings::from_scenario(&scn), None).map_err(|e| e.to_string())?;
    let label = format!("bed {}", replica + 1);
    let mut cb = hook.progress(&label);
    let mut note = |m: &str| hook.note(m);
    let opts = RunOptions {
        threads,
        until: Some(granum_study::cell::Stage::Fill),
        progress: Some(&mut cb),
        notice: Some(&mut note),
        ..Default::default()
    };
    run_cell(&bed, &scn, &mut sampler, opts)
        .map_err(|e| format!("shared bed {}: {e}", bed.display()))?;
    if !RunDir::new(&bed)
        .stage_file(granum_study::cell::Stage::Fill)
        .is_file()
    {
        return Err(format!(
            "{}: the bed was not made (no stage file after the fill)",
            bed.display()
        ));
    }
    Ok(())
}

/// Runs one point directory (its params.json says what).
fn run_one(dir: &Path, preset: &str, threads: usize, hook: &Hook) -> Result<(), String> {
    let cell = CellPreset::from_name(preset).map_err(|e| e.to_string())?;
    let params = PointParams::read(dir).map_err(|e| e.to_string())?;
    let scn = point_scenario(cell, &params);
    let from = params.bed.as_ref().map(|b| dir.join(b));
    if let Some(f) = &from {
        if !f.is_file() {
            return Err(format!(
                "the shared bed {} does not exist (run with shared_bed=True to make it)",
                f.display()
            ));
        }
    }
    let _lock = DirLock::take(dir, granum_study::rundir::LOCK, "granum run-point")?;
    let mut cb = hook.progress(&params.dir);
    let mut note = |m: &str| hook.note(m);
    let opts = RunOptions {
        threads,
        progress: Some(&mut cb),
        notice: Some(&mut note),
        from,
        ..Default::default()
    };
    let m = granum_study::point::run_point(dir, &scn, opts).map_err(|e| e.to_string())?;
    if let Some(m) = m {
        hook.note(format!(
            "{}: S/d = {:.3} ± {:.3}, peak sqrt(K2)/p (away from the walls) = {:.4} ± {:.4}",
            params.dir,
            m.s_over_d.value,
            m.s_over_d.stderr.unwrap_or(f64::NAN),
            m.skew_max_inner.map_or(f64::NAN, |e| e.value),
            m.skew_max_inner.and_then(|e| e.stderr).unwrap_or(f64::NAN)
        ));
    }
    Ok(())
}

/// The study table as a list of dicts (empty cells as None, numbers as float).
fn rows_to_py<'py>(py: Python<'py>, csv: &str) -> PyResult<Bound<'py, PyList>> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let out = PyList::empty(py);
    for line in lines {
        let d = PyDict::new(py);
        for (k, cell) in header.iter().zip(line.split(',')) {
            if cell.is_empty() {
                d.set_item(k, py.None())?;
            } else if let (Ok(v), false) = (cell.parse::<f64>(), matches!(*k, "name" | "campaign"))
            {
                d.set_item(k, v)?;
            } else {
                d.set_item(k, cell)?;
            }
        }
        out.append(d)?;
    }
    Ok(out)
}

fn parse_campaigns(list: &[String]) -> PyResult<Vec<Campaign>> {
    list.iter()
        .map(|s| {
            let s = s.trim();
            let mut c = s.chars();
            match (c.next(), c.next()) {
                (Some(l), None) => Campaign::from_letter(l.to_ascii_uppercase()),
                _ => None,
            }
            .ok_or_else(|| verr(format!("campaigns: {s:?} is not a campaign letter A-F")))
        })
        .collect()
}

/// Runs the parameter study (campaigns A-F) of a preset in ``out`` (default
/// ``study-<preset>``) in this process and writes ``study.csv``.
///
/// ``points`` (``"A_0"``, ``"B_1"``, ...) or ``campaigns`` (``"B"``, ...)
/// select what to run (neither: everything); ``replicas`` runs every point
/// with independent seeds; ``shared_bed`` starts every point's shear from one
/// bed per replica; ``jobs`` points run side by side on ``threads`` threads
/// each (default: chosen from the cell size and the cores). ``dry_run``
/// returns the plan only; ``collect`` only builds the table.
///
/// Returns a dict: ``selected``, ``out``, ``csv``, ``rows`` (the table, one
/// dict per named point), ``ran``, ``failed`` (point directory: error; a
/// failed point does not stop the others). Progress, Ctrl-C and a raising
/// ``progress`` behave as in :func:`granum.run`; finished points are kept
/// and unfinished ones continue from their checkpoints when run again. The
/// directory is the command line's (``granum study --status``/``--collect``).
#[pyfunction]
#[pyo3(signature = (
    preset="smoke", *, out=None, points=None, campaigns=None, replicas=1, shared_bed=false,
    jobs=None, threads=None, dry_run=false, collect=false, progress=None, quiet=false
))]
#[allow(clippy::too_many_arguments)]
pub fn study<'py>(
    py: Python<'py>,
    preset: &str,
    out: Option<PathBuf>,
    points: Option<Vec<String>>,
    campaigns: Option<Vec<String>>,
    replicas: u32,
    shared_bed: bool,
    jobs: Option<usize>,
    threads: Option<usize>,
    dry_run: bool,
    collect: bool,
    progress: Option<Py<PyAny>>,
    quiet: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let study_preset: Preset = preset.parse().map_err(verr)?;
    let cell = CellPreset::from_name(preset).map_err(verr)?;
    let plan = Plan::new(study_preset);
    let named: Vec<NamedPoint> = points
        .unwrap_or_default()
        .iter()
        .map(|s| NamedPoint::parse(s.trim()))
        .collect::<Result<_, _>>()
        .map_err(|e| verr(format!("points: {e}")))?;
    let camps = parse_campaigns(&campaigns.unwrap_or_default())?;
    let selected: Vec<String> = plan
        .select(&named, &camps)
        .map_err(verr)?
        .into_iter()
        .map(|d| d.dir_name())
        .collect();
    let result = PyDict::new(py);
    result.set_item("selected", selected.clone())?;
    if dry_run {
        result.set_item("plan", plan.describe())?;
        return Ok(result);
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("study-{preset}")));
    fs::create_dir_all(&out).map_err(|e| verr(format!("creating {}: {e}", out.display())))?;
    let _lock = DirLock::take(&out, granum_study::lock::STUDY_LOCK, "granum study")
        .map_err(PyRuntimeError::new_err)?;
    let replicas = replicas.max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let split = granum_study::layout::choose_split(
        cell.scenario().n_flow(),
        selected.len() * replicas as usize,
        cores,
        jobs,
        threads,
    );
    for r in 0..replicas {
        plan.write_point_dirs_with(&replica_dir(&out, r), r, shared_bed)
            .map_err(verr)?;
    }
    let mut record = StudyRecord::open(&out, preset).map_err(verr)?;
    let mut ran = Vec::new();
    let mut failed: Vec<(String, String)> = Vec::new();
    if !collect {
        record.select(&selected);
        record.write(&out).map_err(verr)?;
        let pending: Vec<PathBuf> = (0..replicas)
            .flat_map(|r| {
                let dir = replica_dir(&out, r);
                plan.pending(&dir)
                    .into_iter()
                    .filter(|d| selected.contains(&d.dir_name()))
                    .map(|d| plan.point_dir(&dir, d))
                    .collect::<Vec<_>>()
            })
            .collect();
        if !quiet {
            eprint_py(
                py,
                &format!(
                    "study {preset}: {} named points, {} distinct, {} selected, {} to run, {} at \
                     a time on {} thread(s) each ({})",
                    plan.named_count(),
                    plan.distinct_count(),
                    selected.len(),
                    pending.len(),
                    split.jobs,
                    split.threads,
                    split.why
                ),
            )?;
        }
        let mut reporter = Reporter::new(progress, quiet);
        if shared_bed {
            let ended = run_workers(py, &mut reporter, 1, |_, hook| {
                (0..replicas)
                    .map(|r| make_shared_bed(&replica_dir(&out, r), preset, r, split.threads, hook))
                    .collect::<Result<Vec<()>, String>>()
            })?;
            match ended {
                Ended::Stopped(e) => return Err(e),
                Ended::Done(mut r) => r
                    .pop()
                    .expect("one worker")
                    .map_err(PyRuntimeError::new_err)
                    .map(|_| ())?,
            }
        }
        let next = AtomicUsize::new(0);
        let outcomes: Mutex<Vec<(PathBuf, Result<(), String>)>> = Mutex::new(Vec::new());
        let workers = split.jobs.min(pending.len()).max(1);
        let ended = run_workers(py, &mut reporter, workers, |_, hook| loop {
            if hook.stopping() {
                break;
            }
            let k = next.fetch_add(1, Ordering::SeqCst);
            let Some(dir) = pending.get(k) else { break };
            let r = run_one(dir, preset, split.threads, hook);
            if let Err(e) = &r {
                hook.note(format!("point failed: {}: {e}", dir.display()));
            }
            outcomes
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push((dir.clone(), r));
        })?;
        for (dir, r) in outcomes.into_inner().unwrap_or_else(|p| p.into_inner()) {
            let name = dir.display().to_string();
            match r {
                Ok(()) => ran.push(name),
                Err(e) => failed.push((name, e)),
            }
        }
        if let Ended::Stopped(e) = ended {
            if !quiet {
                eprint_py(
                    py,
                    &format!(
                        "stopped; the study in {} continues where it stopped when run again \
                         (finished points are kept, unfinished ones resume from their checkpoints)",
                        out.display()
                    ),
                )?;
            }
            return Err(e);
        }
    }
    let rows = collect_rows_replicated(&plan, &out, replicas);
    let csv_path = out.join(STUDY_CSV);
    write_csv(&csv_path, &rows).map_err(verr)?;
    let done = rows.iter().filter(|r| r.s_over_d.is_some()).count();
    if !quiet {
        eprint_py(
            py,
            &format!(
                "study {preset}: {done} of {} named points have results; table {} (figures and \
                 report: granum study --preset {preset} --out {} --collect)",
                rows.len(),
                csv_path.display(),
                out.display()
            ),
        )?;
    }
    result.set_item("out", out.display().to_string())?;
    result.set_item("csv", csv_path.display().to_string())?;
    result.set_item("rows", rows_to_py(py, &rows_to_csv(&rows))?)?;
    result.set_item("ran", ran)?;
    let f = PyDict::new(py);
    for (k, v) in failed {
        f.set_item(k, v)?;
    }
    result.set_item("failed", f)?;
    Ok(result)
}
