//! Where a study stands: every selected point done, running, queued, failed or not
//! started, from the point's products, its lock, its log and, for points submitted
//! to SLURM, what the queue (or the accounting) says of its array task.
//!
//! The rules, first match wins:
//!
//! 1. `done` marker and readable `metrics.json`: **done** (elapsed: run.json's wall time);
//! 2. a live process holds the point lock (an OS file lock, released when its
//!    process ends, see [`crate::lock`]): **running**;
//! 3. the point's latest array task is pending / running in the queue: **queued** /
//!    **running**; ended otherwise than completed, or completed without products:
//!    **failed**;
//! 4. the point was attempted (a `point.log`) and nothing runs it: **failed**;
//! 5. otherwise **not started**.
//!
//! Remaining time is an estimate: for a running point, its elapsed time scaled by the
//! simulated time still to go (stages at their caps); for a point yet to run, the mean
//! wall time of the finished ones (else the sizing model's time at the recorded speed);
//! the sum is divided by the number of points running at once.

use granum_run::rundir::RunDir;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

use crate::slurm_queue::{QueueError, TaskState};
use crate::study_record::StudyRecord;
use granum_campaign::{is_done, Plan};
use granum_run::rundir::POINT_LOG;

/// Lock file of a point being run (see [`crate::lock`]).
pub use crate::lock::POINT_LOCK;
pub use granum_run::rundir::TASK_RECORD;

/// A point's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Products complete.
    Done,
    /// Being run.
    Running,
    /// Waiting in a queue.
    Queued,
    /// Ended without products.
    Failed,
    /// Never attempted.
    NotStarted,
}

impl State {
    /// The word shown.
    pub fn word(self) -> &'static str {
        match self {
            State::Done => "done",
            State::Running => "running",
            State::Queued => "queued",
            State::Failed => "failed",
            State::NotStarted => "not started",
        }
    }

    const ALL: [State; 5] = [
        State::Done,
        State::Running,
        State::Queued,
        State::Failed,
        State::NotStarted,
    ];
}

/// One point's status.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointStatus {
    /// Point directory name.
    pub dir: String,
    /// Named points it stands for.
    pub names: Vec<String>,
    /// Its state.
    pub state: State,
    /// What decided it (queue reason, exit code, the log's last error line, …).
    pub detail: String,
    /// SLURM task `job_task`, if submitted.
    pub slurm_task: Option<String>,
    /// Wall seconds so far (done: in all).
    pub elapsed_s: Option<f64>,
    /// Estimated seconds still to run.
    pub remaining_s: Option<f64>,
    /// Its log.
    pub log: Option<PathBuf>,
}

/// The study's status.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyStatus {
    /// Study directory.
    pub study_dir: PathBuf,
    /// Preset.
    pub preset: String,
    /// Selected points.
    pub points: Vec<PointStatus>,
    /// Count per state word.
    pub counts: BTreeMap<&'static str, usize>,
    /// Seconds since the first submission or the first point's start.
    pub elapsed_s: Option<f64>,
    /// Estimated seconds until every point has ended.
    pub remaining_s: Option<f64>,
    /// Where the queue could not be asked.
    pub queue_errors: Vec<String>,
    /// One line.
    pub summary: String,
}

impl StudyStatus {
    /// Every selected point is done.
    pub fn all_done(&self) -> bool {
        self.points.iter().all(|p| p.state == State::Done)
    }

    /// The status as text for a person: one line per point, then the summary.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "study {} ({}), {} points",
            self.study_dir.display(),
            self.preset,
            self.points.len()
        );
        let _ = writeln!(
            s,
            "  {:<22} {:<11} {:>9} {:>9}  {:<10} detail",
            "point", "state", "elapsed", "left", "slurm"
        );
        for p in &self.points {
            let _ = writeln!(
                s,
                "  {:<22} {:<11} {:>9} {:>9}  {:<10} {}",
                p.dir,
                p.state.word(),
                duration(p.elapsed_s),
                duration(p.remaining_s),
                p.slurm_task.as_deref().unwrap_or("-"),
                p.detail
            );
            if p.state == State::Failed {
                if let Some(l) = &p.log {
                    let _ = writeln!(s, "  {:<22} log: {}", "", l.display());
                }
            }
        }
        for e in &self.queue_errors {
            let _ = writeln!(s, "  queue: {e}");
        }
        let _ = writeln!(s, "{}", self.summary);
        s
    }
}

/// `1h02m`, `3m05s`, `42s`, or `-`.
pub fn duration(s: Option<f64>) -> String {
    let Some(s) = s.filter(|s| s.is_finite() && *s >= 0.0) else {
        return "-".into();
    };
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s % 3600 / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

fn now_unix() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

fn mtime_unix(p: &Path) -> Option<f64> {
    fs::metadata(p)
        .ok()?
        .modified()
        .ok()?
        .duration_since(UNIX_EPOCH)
        .ok()
        .map(|d| d.as_secs_f64())
}

/// The `key=value` words of a task record.
fn task_record(dir: &Path) -> BTreeMap<String, String> {
    fs::read_to_string(dir.join(TASK_RECORD))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|w| w.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// The last line of the log that says what went wrong.
fn last_error_line(log: &Path) -> Option<String> {
    let text = fs::read_to_string(log).ok()?;
    text.lines()
        .rev()
        .find(|l| l.starts_with("error") || l.contains("panicked"))
        .map(|l| l.chars().take(200).collect())
}

/// Fraction of a running point's simulated time done, from its timeseries (stages at
/// their caps).
fn progress_fraction(dir: &Path, plan_scenario: &granum_io::scenario::Scenario) -> Option<f64> {
    let path = RunDir::new(dir).timeseries();
    let text = fs::read_to_string(&path).ok()?;
    // the last complete row (a running point may be writing the next one)
    let last_line = text.lines().rfind(|l| !l.is_empty())?;
    let header = text.lines().next()?;
    let last = granum_run::timeseries::parse(&format!("{header}\n{last_line}\n"), &path)
        .ok()?
        .pop()?;
    let (stage, t) = (last.stage.as_str(), last.time);
    let st = &plan_scenario.stages;
    let before = match stage {
        "walls" => 0.0,
        "fill" => st.wall_max_time,
        "shear" => st.wall_max_time + st.fill_max_time,
        _ => return None,
    };
    let total = st.wall_max_time + st.fill_max_time + st.shear_time;
    Some(((before + t) / total).clamp(1e-3, 1.0))
}

/// Asks the queue about an array job (a trait so tests can answer instead).
pub trait Queue {
    /// The tasks of `array_job`.
    fn tasks(&self, array_job: &str) -> Result<BTreeMap<usize, TaskState>, QueueError>;
}

/// The real SLURM tools.
pub struct SlurmQueue;

impl Queue for SlurmQueue {
    fn tasks(&self, array_job: &str) -> Result<BTreeMap<usize, TaskState>, QueueError> {
        crate::slurm_queue::array_tasks(array_job)
    }
}

/// The status of the study in `study_dir` (its `study.json` says the preset and the
/// selection), asking `queue` about submitted tasks.
pub fn study_status(
    study_dir: &Path,
    record: &StudyRecord,
    plan: &Plan,
    scenario: &granum_io::scenario::Scenario,
    queue: &dyn Queue,
) -> StudyStatus {
    let now = now_unix();
    let mut cache: BTreeMap<String, Result<BTreeMap<usize, TaskState>, QueueError>> =
        BTreeMap::new();
    let mut points = Vec::new();
    let mut starts: Vec<f64> = record
        .submissions
        .iter()
        .map(|s| s.submitted_unix as f64)
        .collect();
    for d in plan
        .run_order()
        .iter()
        .filter(|d| record.selected.contains(&d.dir_name()))
    {
        let name = d.dir_name();
        let dir = plan.point_dir(study_dir, d);
        let log = dir.join(POINT_LOG);
        let has_log = log.is_file();
        if let Some(t) = mtime_unix(&dir.join("params.json")).filter(|_| has_log) {
            starts.push(t);
        }
        let mut p = PointStatus {
            dir: name.clone(),
            names: d.names(),
            state: State::NotStarted,
            detail: String::new(),
            slurm_task: None,
            elapsed_s: None,
            remaining_s: None,
            log: has_log.then(|| log.clone()),
        };
        let sub = record.latest_task(&name);
        if let Some((s, k)) = sub {
            p.slurm_task = Some(if s.ranks > 1 {
                format!("{}_{k} ({} ranks)", s.array_job, s.ranks)
            } else {
                format!("{}_{k}", s.array_job)
            });
        }
        if is_done(&dir) {
            p.state = State::Done;
            p.elapsed_s = granum_run::run::read_summary(&dir)
                .ok()
                .map(|r| r.wall_seconds);
            p.detail = "metrics.json written".into();
        } else if let Some(owner) = crate::lock::holder(&dir.join(POINT_LOCK)) {
            p.state = State::Running;
            p.elapsed_s = mtime_unix(&dir.join(POINT_LOCK)).map(|t| now - t);
            p.detail = owner.describe();
        } else if let Some((s, k)) = sub {
            let tasks = cache
                .entry(s.array_job.clone())
                .or_insert_with(|| queue.tasks(&s.array_job));
            let rec = task_record(&dir);
            let rec_here = rec.get("job").is_some_and(|j| *j == s.array_job);
            match tasks.as_ref().ok().and_then(|t| t.get(&k)) {
                Some(t) if t.is_queued() => {
                    p.state = State::Queued;
                    p.detail = format!(
                        "{}{}",
                        t.state.to_lowercase(),
                        t.reason
                            .as_ref()
                            .map(|r| format!(" ({r})"))
                            .unwrap_or_default()
                    );
                }
                Some(t) if t.is_running() => {
                    p.state = State::Running;
                    p.elapsed_s = t.run_time_s.map(|s| s as f64);
                    p.detail = format!("slurm {}", t.state.to_lowercase());
                }
                Some(t) => {
                    p.state = State::Failed;
                    p.elapsed_s = t.run_time_s.map(|s| s as f64);
                    p.detail = format!(
                        "slurm {} exit {}{}",
                        t.state.to_lowercase(),
                        t.exit_code.as_deref().unwrap_or("?"),
                        t.reason
                            .as_ref()
                            .map(|r| format!(" ({r})"))
                            .unwrap_or_default()
                    );
                }
                None if rec_here => {
                    p.state = State::Failed;
                    p.detail = format!(
                        "task ended with exit {}",
                        rec.get("exit").map(String::as_str).unwrap_or("?")
                    );
                }
                None if has_log => {
                    p.state = State::Failed;
                    p.detail = "ended without results (the queue no longer knows the task)".into();
                }
                None => {
                    p.detail = match tasks {
                        Err(_) => "submitted; the queue does not answer".into(),
                        Ok(_) => "submitted; not in the queue".into(),
                    };
                }
            }
            if p.state == State::Failed {
                if let Some(e) = last_error_line(&log) {
                    p.detail = format!("{}: {e}", p.detail);
                }
            }
        } else if has_log {
            p.state = State::Failed;
            p.detail = last_error_line(&log)
                .unwrap_or_else(|| "ended without results (interrupted?)".into());
        }
        points.push(p);
    }

    // remaining time
    let done_walls: Vec<f64> = points
        .iter()
        .filter(|p| p.state == State::Done)
        .filter_map(|p| p.elapsed_s)
        .collect();
    let per_point = if done_walls.is_empty() {
        record
            .submissions
            .last()
            .and_then(|s| s.speed)
            .map(|v| crate::sizing::particle_steps(scenario) / v * crate::sizing::CG_OVERHEAD)
    } else {
        Some(done_walls.iter().sum::<f64>() / done_walls.len() as f64)
    };
    for p in &mut points {
        p.remaining_s = match p.state {
            State::Done | State::Failed => Some(0.0),
            State::Running => {
                let dir = study_dir.join(&p.dir);
                match (p.elapsed_s, progress_fraction(&dir, scenario)) {
                    (Some(e), Some(f)) => Some(e * (1.0 - f) / f),
                    _ => per_point.map(|t| (t - p.elapsed_s.unwrap_or(0.0)).max(0.0)),
                }
            }
            State::Queued | State::NotStarted => per_point,
        };
    }
    let running = points.iter().filter(|p| p.state == State::Running).count();
    let remaining = points
        .iter()
        .map(|p| p.remaining_s)
        .sum::<Option<f64>>()
        .map(|s| s / running.max(1) as f64);
    let elapsed = starts
        .iter()
        .copied()
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
        .map(|t0| now - t0);
    let mut counts = BTreeMap::new();
    for s in State::ALL {
        counts.insert(s.word(), points.iter().filter(|p| p.state == s).count());
    }
    let queue_errors: Vec<String> = cache
        .values()
        .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
        .collect();
    let n = points.len();
    let summary = format!(
        "{n} points: {} done, {} running, {} queued, {} failed, {} not started; elapsed {}, about {} left{}",
        counts["done"],
        counts["running"],
        counts["queued"],
        counts["failed"],
        counts["not started"],
        duration(elapsed),
        duration(remaining),
        if n > 0 && counts["done"] == n { " (all done)" } else { "" }
    );
    StudyStatus {
        study_dir: study_dir.to_path_buf(),
        preset: record.preset.clone(),
        points,
        counts,
        elapsed_s: elapsed,
        remaining_s: remaining,
        queue_errors,
        summary,
    }
}
