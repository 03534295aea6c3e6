//! `granum.study`: the parameter study (campaigns A-F) in this process, the
//! points run on worker threads, then the study table.
//!
//! The directory layout, the point parameters, the run order, the table and
//! the lock files are granum-campaign's and granum-study's, as for the
//! command line, so a study started here can be continued, inspected (`granum study --status`) or
//! given its figures (`granum study --collect`) by the command line, and the
//! other way round. Beyond calls into those crates this file holds only what
//! Python needs: the worker threads with progress and Ctrl-C, and the
//! conversion of the table to dicts.

use crate::runner::{eprint_py, run_workers, Ended, Hook, Reporter};
use granum_campaign::{replica_dir, Campaign, Cell, NamedPoint, Plan, Preset, StudyRow, BED_DIR};
use granum_run::run::RunOptions;
use granum_run::rundir::RunDir;
use granum_study::study::PointJob;
use granum_study::study_record::StudyRecord;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

fn verr(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Makes the shared bed of a (replica) study directory with the command
/// line's recipe ([`granum_study::study::shared_bed_scenario`]), with progress
/// and stop points.
fn make_shared_bed(
    dir: &Path,
    preset: Preset,
    replica: u32,
    threads: usize,
    hook: &Hook,
) -> Result<(), String> {
    let bed = dir.join(BED_DIR);
    if RunDir::new(&bed)
        .stage_file(granum_run::cell::Stage::Fill)
        .is_file()
    {
        return Ok(());
    }
    hook.note(format!(
        "making the shared bed {} (walls and fill)",
        bed.display()
    ));
    let label = format!("bed {}", replica + 1);
    let mut cb = hook.progress(&label);
    let mut note = |m: &str| hook.note(m);
    let opts = RunOptions {
        threads,
        progress: Some(&mut cb),
        notice: Some(&mut note),
        cancel: Some(hook.cancel()),
        ..Default::default()
    };
    let scn = granum_study::study::shared_bed_scenario(preset, replica);
    granum_study::point::prepare_bed(&bed, &scn, opts)
        .map(|_| ())
        .map_err(|e| format!("shared bed {}: {e}", bed.display()))
}

/// Runs one point directory (its params.json says what) as `granum
/// run-point` does: under the point's lock, resuming what exists.
fn run_one(dir: &Path, preset: Preset, threads: usize, hook: &Hook) -> Result<(), String> {
    let job = PointJob::load(dir, preset).map_err(|e| e.to_string())?;
    let lock = job.lock().map_err(|e| e.to_string())?;
    let mut cb = hook.progress(&job.params.dir);
    let mut note = |m: &str| hook.note(m);
    let m = job
        .run(
            Some(&lock),
            threads,
            Some(&mut cb),
            Some(&mut note),
            Some(hook.cancel()),
            granum_run::engine::Ranks::One,
        )
        .map_err(|e| e.to_string())?;
    if let Some(m) = m {
        hook.note(format!(
            "{}: S/d = {:.3} ± {:.3}, peak sqrt(K2)/p (away from the walls) = {:.4} ± {:.4}",
            job.params.dir,
            m.s_over_d.value,
            m.s_over_d.stderr.unwrap_or(f64::NAN),
            m.skew_max_inner.map_or(f64::NAN, |e| e.value),
            m.skew_max_inner.and_then(|e| e.stderr).unwrap_or(f64::NAN)
        ));
    }
    Ok(())
}

/// The study table as a list of dicts (missing numbers as None).
fn rows_to_py<'py>(py: Python<'py>, rows: &[StudyRow]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for r in rows {
        let d = PyDict::new(py);
        for (k, cell) in r.cells() {
            match cell {
                Cell::Text(t) => d.set_item(k, t)?,
                Cell::Coef(c) => d.set_item(k, c.as_f64())?,
                Cell::Num(v) => d.set_item(k, v.filter(|x| x.is_finite()))?,
                // one value per bed, a list (empty for one run)
                Cell::PerBed(v) => d.set_item(
                    k,
                    v.into_iter()
                        .map(|x| x.filter(|x| x.is_finite()))
                        .collect::<Vec<_>>(),
                )?,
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
/// ``study-<preset>``) in this process and writes ``study.csv``, the figures
/// and ``report.html``.
///
/// ``points`` (``"A_0"``, ``"B_1"``, ...) or ``campaigns`` (``"B"``, ...)
/// select what to run (neither: everything); ``replicas`` runs every point
/// with independent seeds; ``shared_bed`` starts every point's shear from one
/// bed per replica; ``jobs`` points run side by side on ``threads`` threads
/// each (default: chosen from the cell size and the cores). ``dry_run``
/// returns the plan only; ``collect`` only builds the table, figures and
/// report from the finished points.
///
/// Returns a dict: ``selected``, ``out``, ``csv``, ``report``, ``figures``,
/// ``rows`` (the table, one dict per named point), ``ran``, ``failed`` (point directory: error; a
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
    let plan = Plan::new(study_preset);
    let named: Vec<NamedPoint> = points
        .unwrap_or_default()
        .iter()
        .map(|s| NamedPoint::parse(s.trim()))
        .collect::<Result<_, _>>()
        .map_err(|e| verr(format!("points: {e}")))?;
    let camps = parse_campaigns(&campaigns.unwrap_or_default())?;
    let selected = granum_study::study::select(&plan, &named, &camps).map_err(verr)?;
    let result = PyDict::new(py);
    result.set_item("selected", selected.clone())?;
    if dry_run {
        result.set_item("plan", plan.describe())?;
        return Ok(result);
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("study-{preset}")));
    let _lock = granum_study::study::lock_study(&out)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let replicas = replicas.max(1);
    let split = granum_study::study::local_split(
        study_preset,
        selected.len() * replicas as usize,
        jobs,
        threads,
    );
    granum_study::study::write_point_dirs(&plan, &out, replicas, shared_bed).map_err(verr)?;
    let mut record = StudyRecord::open(&out, preset).map_err(verr)?;
    let mut ran = Vec::new();
    let mut failed: Vec<(String, String)> = Vec::new();
    if !collect {
        record.select(&selected);
        record.write(&out).map_err(verr)?;
        let pending = granum_study::study::pending_points(&plan, &out, replicas, &selected);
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
                    .map(|r| {
                        make_shared_bed(&replica_dir(&out, r), study_preset, r, split.threads, hook)
                    })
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
            let r = run_one(dir, study_preset, split.threads, hook);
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
    let design = granum_study::report::Design {
        replicas,
        shared_bed,
    };
    let collected = py
        .detach(|| granum_study::report::collect(&out, study_preset, &plan, design))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let files = py
        .detach(|| granum_plot::render_all(&out, &collected.report))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let rows = collected.rows;
    let csv_path = collected.table;
    let report_path = files
        .iter()
        .find(|f| f.ends_with("report.html"))
        .cloned()
        .unwrap_or_else(|| out.join("report.html"));
    let done = rows.iter().filter(|r| r.s_over_d.is_some()).count();
    if !quiet {
        eprint_py(
            py,
            &format!(
                "study {preset}: {done} of {} named points have results; table {}, report {}",
                rows.len(),
                csv_path.display(),
                report_path.display()
            ),
        )?;
    }
    result.set_item("out", out.display().to_string())?;
    result.set_item("csv", csv_path.display().to_string())?;
    result.set_item("report", report_path.display().to_string())?;
    result.set_item(
        "figures",
        files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "png"))
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    result.set_item("rows", rows_to_py(py, &rows)?)?;
    result.set_item("ran", ran)?;
    let f = PyDict::new(py);
    for (k, v) in failed {
        f.set_item(k, v)?;
    }
    result.set_item("failed", f)?;
    Ok(result)
}
