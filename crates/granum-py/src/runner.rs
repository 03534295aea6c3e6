//! Long work off the interpreter: the work runs on worker threads without
//! the GIL while the calling thread shows progress, calls the user's
//! progress callback and checks for Ctrl-C.
//!
//! Stopping: Ctrl-C or a raising callback sets the stop flag, which the
//! workers hand to granum-run's run loop as `RunOptions::cancel`; the run
//! writes a checkpoint at the step it has reached and returns, so running it
//! again continues from exactly there. Work between runs checks
//! [`Hook::stopping`].

use granum_run::run::ProgressInfo;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What workers tell the calling thread.
pub enum Msg {
    /// Progress of a run.
    Progress {
        /// The run's label (its name, or a study point's directory name).
        label: String,
        /// What the run loop reported.
        info: ProgressInfo,
    },
    /// A line for the user.
    Note(String),
}

/// A worker's side: messages out, the stop flag in.
#[derive(Clone)]
pub struct Hook {
    tx: Sender<Msg>,
    stop: Arc<AtomicBool>,
}

impl Hook {
    /// True once a stop has been asked for.
    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// The stop flag, for `RunOptions::cancel`.
    pub fn cancel(&self) -> &AtomicBool {
        &self.stop
    }

    /// Sends a note to be shown to the user.
    pub fn note(&self, text: impl Into<String>) {
        let _ = self.tx.send(Msg::Note(text.into()));
    }

    /// A progress callback for `RunOptions::progress`: forwards the progress.
    pub fn progress(&self, label: &str) -> impl FnMut(&ProgressInfo) + '_ {
        let label = label.to_string();
        move |p: &ProgressInfo| {
            let _ = self.tx.send(Msg::Progress {
                label: label.clone(),
                info: p.clone(),
            });
        }
    }
}

/// How the calling thread reports progress.
pub struct Reporter {
    callback: Option<Py<PyAny>>,
    quiet: bool,
    every: Duration,
    last: Option<Instant>,
}

impl Reporter {
    /// `callback(dict)` for every progress message when given; otherwise a
    /// line on `sys.stderr` every few seconds unless `quiet`.
    pub fn new(callback: Option<Py<PyAny>>, quiet: bool) -> Self {
        Self {
            callback,
            quiet,
            every: Duration::from_secs(5),
            last: None,
        }
    }

    fn show(&mut self, py: Python<'_>, msg: Msg) -> PyResult<()> {
        match msg {
            Msg::Note(text) => {
                if !self.quiet {
                    eprint_py(py, &text)?;
                }
            }
            Msg::Progress { label, info } => {
                if let Some(cb) = &self.callback {
                    let d = progress_dict(py, &label, &info)?;
                    cb.call1(py, (d,))?;
                } else if !self.quiet && self.last.is_none_or(|t| t.elapsed() >= self.every) {
                    self.last = Some(Instant::now());
                    eprint_py(py, &progress_line(&label, &info))?;
                }
            }
        }
        Ok(())
    }
}

/// Writes a line to Python's `sys.stderr` (so that notebooks show it).
pub fn eprint_py(py: Python<'_>, text: &str) -> PyResult<()> {
    let err = py.import("sys")?.getattr("stderr")?;
    err.call_method1("write", (format!("{text}\n"),))?;
    err.call_method0("flush")?;
    Ok(())
}

fn progress_dict<'py>(
    py: Python<'py>,
    label: &str,
    p: &ProgressInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("label", label)?;
    d.set_item("stage", p.stage.name())?;
    d.set_item("time", p.stage_time)?;
    d.set_item("target", p.stage_target)?;
    d.set_item("particles", p.particles)?;
    d.set_item("particle_steps_per_s", p.particle_steps_per_s)?;
    d.set_item("eta_s", p.eta_s)?;
    Ok(d)
}

fn progress_line(label: &str, p: &ProgressInfo) -> String {
    let eta = p
        .eta_s
        .map(|s| format!(", ETA {}", fmt_secs(s)))
        .unwrap_or_default();
    let target = if p.stage == granum_run::cell::Stage::Shear {
        format!("{:.0}", p.stage_target)
    } else {
        format!("<={:.0}", p.stage_target)
    };
    format!(
        "{label} {:<5} t = {:>8.1} / {target:<6} {:>6} particles, {:.2e} particle-steps/s{eta}",
        p.stage.name(),
        p.stage_time,
        p.particles,
        p.particle_steps_per_s,
    )
}

fn fmt_secs(s: f64) -> String {
    let s = s.max(0.0) as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

/// How work ended.
pub enum Ended<T> {
    /// It returned (its own result).
    Done(T),
    /// It was stopped; the error to raise (KeyboardInterrupt, or what the
    /// progress callback raised).
    Stopped(PyErr),
}

/// Runs `work` on `n_workers` threads (each gets the worker index and a
/// [`Hook`]) while this thread reports progress and watches for Ctrl-C and a
/// raising callback. Returns the workers' results in order, or the error
/// that stopped them.
pub fn run_workers<T, F>(
    py: Python<'_>,
    reporter: &mut Reporter,
    n_workers: usize,
    work: F,
) -> PyResult<Ended<Vec<T>>>
where
    T: Send,
    F: Fn(usize, &Hook) -> T + Sync,
{
    let (tx, rx) = mpsc::channel();
    let stop = Arc::new(AtomicBool::new(false));
    let hook = Hook {
        tx,
        stop: stop.clone(),
    };
    let mut first_err: Option<PyErr> = None;
    let results = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n_workers.max(1))
            .map(|i| {
                let hook = hook.clone();
                let work = &work;
                s.spawn(move || panic::catch_unwind(AssertUnwindSafe(|| work(i, &hook))))
            })
            .collect();
        drop(hook);
        pump(py, reporter, &Mutex::new(rx), &stop, &mut first_err, || {
            handles.iter().all(|h| h.is_finished())
        });
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(Err))
            .collect::<Vec<_>>()
    });
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Ok(v) => out.push(v),
            Err(payload) => {
                let what = payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                return Err(PyRuntimeError::new_err(format!(
                    "granum stopped on an internal error: {what}"
                )));
            }
        }
    }
    match first_err {
        Some(e) => Ok(Ended::Stopped(e)),
        None => Ok(Ended::Done(out)),
    }
}

/// Shows messages and checks signals until `finished()`; a raising callback
/// or Ctrl-C sets the stop flag (the first such error is kept).
fn pump(
    py: Python<'_>,
    reporter: &mut Reporter,
    rx: &Mutex<Receiver<Msg>>,
    stop: &AtomicBool,
    first_err: &mut Option<PyErr>,
    finished: impl Fn() -> bool,
) {
    loop {
        let got = py.detach(|| {
            rx.lock()
                .unwrap_or_else(|p| p.into_inner())
                .recv_timeout(Duration::from_millis(100))
        });
        let rx = rx.lock().unwrap_or_else(|p| p.into_inner());
        let mut msgs = Vec::new();
        match got {
            Ok(m) => {
                msgs.push(m);
                msgs.extend(rx.try_iter());
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {}
        }
        for m in msgs {
            if first_err.is_some() {
                continue;
            }
            if let Err(e) = reporter.show(py, m) {
                *first_err = Some(e);
                stop.store(true, Ordering::SeqCst);
            }
        }
        if let Err(e) = py.check_signals() {
            if first_err.is_none() {
                *first_err = Some(e);
            }
            stop.store(true, Ordering::SeqCst);
        }
        if finished() {
            // drain what is left so that notes are not lost
            for m in rx.try_iter() {
                if first_err.is_none() {
                    let _ = reporter.show(py, m);
                }
            }
            break;
        }
    }
}
