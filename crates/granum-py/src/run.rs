//! `granum.run`: one shear-cell run (walls, fill, shear, products) in a run
//! directory, as `granum run` does, interruptible and resumable.

use crate::load::load_dir;
use crate::runner::{eprint_py, run_workers, Ended, Reporter};
use granum_io::scenario::Scenario;
use granum_run::cell::Stage;
use granum_run::run::{has_checkpoint, RunOptions};
use granum_run::rundir::RunDir;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// The run to do: its directory and scenario (an unfinished run in the
/// directory is continued with its own scenario, as the command line does).
fn plan(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    quiet: bool,
) -> PyResult<(PathBuf, Scenario)> {
    let own = |dir: &Path| -> PyResult<Option<Scenario>> {
        let f = RunDir::new(dir).scenario();
        if f.is_file() && has_checkpoint(dir) {
            Ok(Some(
                Scenario::from_file(&f).map_err(|e| PyValueError::new_err(e.to_string()))?,
            ))
        } else {
            Ok(None)
        }
    };
    match (scenario, out) {
        (None, None) => Err(PyValueError::new_err(
            "give a scenario (a preset name, a TOML file or a dict), or out= a run directory \
             to continue",
        )),
        (None, Some(dir)) => match own(&dir)? {
            Some(s) => Ok((dir, s)),
            None if RunDir::new(&dir).run_json().is_file() => {
                let s = Scenario::from_file(&RunDir::new(&dir).scenario())
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                Ok((dir, s))
            }
            None => Err(PyValueError::new_err(format!(
                "{} holds no run to continue (no scenario.toml with a checkpoint); give a scenario",
                dir.display()
            ))),
        },
        (Some(obj), out) => {
            let s = crate::scenario::resolve(obj)?;
            let dir = out.unwrap_or_else(|| PathBuf::from(format!("run-{}", s.name)));
            match own(&dir)? {
                Some(o) => {
                    if !quiet {
                        let note = if o == s {
                            String::new()
                        } else {
                            " (it differs from the scenario given, which is not used)".into()
                        };
                        eprint_py(
                            py,
                            &format!(
                                "continuing the run in {} with its own scenario.toml{note}",
                                dir.display()
                            ),
                        )?;
                    }
                    Ok((dir, o))
                }
                None => Ok((dir, s)),
            }
        }
    }
}

/// Runs (or continues) a split-bottom shear cell: walls, fill, shear, then
/// the coarse-grained fields and metrics; returns ``load(out)``.
///
/// ``scenario``: a preset name (``"smoke"``, ``"quick"``, ``"paper"``), a
/// path to a scenario TOML file, or a dict of the TOML's tables; a dict with
/// the key ``"preset"`` starts from that preset and overrides the values it
/// gives. ``out``: the run directory (default ``run-<name>``); an unfinished
/// run there is continued with its own scenario (``scenario`` may then be
/// left out). ``mu``: ``(mu_s, mu_r, mu_t)`` overriding the scenario's.
/// ``until``: ``"walls"`` or ``"fill"``, stop after that stage (returns
/// None). ``start_from``: another run's stage file to start from.
///
/// The run goes on in a worker thread without the GIL. ``progress(dict)`` is
/// called about twice a second (keys ``label``, ``stage``, ``time``,
/// ``target``, ``particles``, ``particle_steps_per_s``, ``eta_s``); without
/// it a line goes to ``sys.stderr`` every few seconds unless ``quiet``.
/// Ctrl-C, or an exception raised by ``progress``, stops the run between two
/// chunks of steps and is raised here; the directory then continues from its
/// last checkpoint when run again.
#[pyfunction]
#[pyo3(signature = (
    scenario=None, *, out=None, threads=1, mu=None, until=None, start_from=None,
    progress=None, quiet=false
))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    threads: usize,
    mu: Option<&Bound<'_, PyAny>>,
    until: Option<&str>,
    start_from: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
    quiet: bool,
) -> PyResult<Option<crate::fields::Fields>> {
    let until = match until {
        None => None,
        Some(s) => match Stage::from_name(s) {
            Some(st @ (Stage::Walls | Stage::Fill)) => Some(st),
            _ => {
                let why = "the shear stage ends the run anyway";
                let msg = format!("until={s:?}: expected \"walls\" or \"fill\" ({why})");
                return Err(PyValueError::new_err(msg));
            }
        },
    };
    if threads == 0 {
        return Err(PyValueError::new_err("threads: need at least 1"));
    }
    let (dir, mut scn) = plan(py, scenario, out, quiet)?;
    if let Some(m) = mu {
        let v = crate::arrays::floats(m, "mu", 3)?;
        scn.contact.mu_s = v[0];
        scn.contact.mu_r = v[1];
        scn.contact.mu_t = v[2];
        scn.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    if let Some(f) = &start_from {
        if !f.is_file() {
            return Err(PyValueError::new_err(format!(
                "start_from: {} is not a stage file",
                f.display()
            )));
        }
    }
    let mut reporter = Reporter::new(progress, quiet);
    let label = scn.name.clone();
    let ended = run_workers(py, &mut reporter, 1, |_, hook| {
        let mut cb = hook.progress(&label);
        let mut note = |m: &str| hook.note(m);
        let opts = RunOptions {
            threads,
            progress: Some(&mut cb),
            notice: Some(&mut note),
            cancel: Some(hook.cancel()),
            until,
            from: start_from.clone(),
            ..Default::default()
        };
        granum_study::point::run_point(&dir, &scn, opts).map_err(|e| e.to_string())
    })?;
    match ended {
        Ended::Stopped(e) => {
            if !quiet {
                eprint_py(
                    py,
                    &format!(
                        "stopped; the run in {} continues from its last checkpoint with \
                         granum.run(out={:?})",
                        dir.display(),
                        dir.display().to_string()
                    ),
                )?;
            }
            Err(e)
        }
        Ended::Done(mut r) => {
            let result = r.pop().expect("one worker");
            let metrics = result
                .map_err(|e| PyRuntimeError::new_err(format!("run in {}: {e}", dir.display())))?;
            if metrics.is_none() || !RunDir::new(&dir).run_json().is_file() {
                if !quiet {
                    let rd = RunDir::new(&dir);
                    let (st, state) = match until {
                        Some(s) => (s.name(), rd.stage_file(s)),
                        None => ("current", rd.checkpoint()),
                    };
                    eprint_py(
                        py,
                        &format!(
                            "stopped after the {st} stage; its state is {} (continue with \
                             granum.run(out=...), or start other runs from it with start_from=)",
                            state.display()
                        ),
                    )?;
                }
                return Ok(None);
            }
            if !quiet {
                eprint_py(py, &format!("done: results in {}", dir.display()))?;
            }
            load_dir(py, &dir).map(Some)
        }
    }
}
