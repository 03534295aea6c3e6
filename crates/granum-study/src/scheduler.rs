//! Running the study's parameter points: local child processes or a SLURM job array.
//!
//! A point is run by an external command (typically `granum run-point <dir>`), given
//! as a [`PointCommand`] in which the argument [`DIR_PLACEHOLDER`] (or any argument
//! containing it) is replaced by the point directory; without a placeholder the
//! directory is appended. A [`Scheduler`] takes a [`Batch`] (the study directory, the
//! point directories and the command) and either runs it to completion ([`Local`]) or
//! hands it to a cluster ([`Slurm`]). What is already done is the caller's business:
//! pass only the pending points (see `campaign::Plan::pending`).
//!
//! # How to add a scheduler
//!
//! Implement [`Scheduler::run`]; report per-point results through `progress` when they
//! are known, and return a [`RunReport`]:
//!
//! ```
//! use granum_study::scheduler::{Batch, Progress, RunReport, Scheduler, SchedulerError};
//!
//! /// Prints the commands instead of running them.
//! struct Echo;
//!
//! impl Scheduler for Echo {
//!     fn name(&self) -> &'static str {
//!         "echo"
//!     }
//!     fn run(
//!         &self,
//!         batch: &Batch,
//!         _progress: &mut dyn FnMut(&Progress<'_>),
//!     ) -> Result<RunReport, SchedulerError> {
//!         let lines: Vec<String> = batch
//!             .points
//!             .iter()
//!             .map(|d| batch.command.shell_line(d))
//!             .collect::<Result<_, _>>()?;
//!         Ok(RunReport::Manual {
//!             script: None,
//!             list: None,
//!             n_tasks: lines.len(),
//!             instructions: lines.join("\n"),
//!         })
//!     }
//! }
//!
//! let batch = Batch::new(
//!     "/tmp/study",
//!     vec!["/tmp/study/ms0_mr0_mt0".into()],
//!     granum_study::scheduler::PointCommand::new("granum", ["run-point", "{dir}"]),
//! );
//! let report = Echo.run(&batch, &mut |_| {}).unwrap();
//! assert!(matches!(report, RunReport::Manual { n_tasks: 1, .. }));
//! ```

use std::ffi::{OsStr, OsString};
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// The argument text replaced by the point directory.
pub const DIR_PLACEHOLDER: &str = "{dir}";
/// Log of a point's command (stdout and stderr, appended), inside the point directory.
pub use granum_run::rundir::POINT_LOG;
/// Folder of the SLURM files inside the study directory.
pub const SLURM_DIR: &str = "slurm";
/// SLURM job-array script name.
pub const SLURM_SCRIPT: &str = "array.sh";
/// List of point directories, one per line, line k + 1 for array task k.
pub const SLURM_LIST: &str = "points.txt";
/// SLURM script of the collect job (run after the array, whatever its outcome).
pub const SLURM_COLLECT_SCRIPT: &str = "collect.sh";

/// Errors of the schedulers (a failing point is an outcome, not an error).
#[derive(Debug, thiserror::Error)]
pub enum SchedulerError {
    /// Nothing to run.
    #[error("no points to run")]
    NoPoints,
    /// An option is unusable.
    #[error("bad scheduler option: {0}")]
    Option(String),
    /// A path cannot be written into a script or list (not UTF-8, or has a newline).
    #[error("path cannot be used in a job script: {0:?}")]
    Path(PathBuf),
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File or directory.
        path: String,
        /// Cause.
        source: io::Error,
    },
    /// `sbatch` ran but failed.
    #[error("sbatch failed ({status}): {stderr}")]
    Submit {
        /// Exit status.
        status: String,
        /// Its stderr.
        stderr: String,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> SchedulerError + '_ {
    move |source| SchedulerError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The command that runs one point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointCommand {
    /// Executable.
    pub program: PathBuf,
    /// Arguments; [`DIR_PLACEHOLDER`] is replaced by the point directory.
    pub args: Vec<String>,
}

fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@%".contains(&b))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn path_text(p: &Path) -> Result<&str, SchedulerError> {
    p.to_str()
        .filter(|s| !s.contains('\n') && !s.contains('\r'))
        .ok_or_else(|| SchedulerError::Path(p.to_path_buf()))
}

impl PointCommand {
    /// A command from a program and its arguments.
    pub fn new<I, S>(program: impl Into<PathBuf>, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        Self {
            program: program.into(),
            args: args.into_iter().map(Into::into).collect(),
        }
    }

    fn has_placeholder(&self) -> bool {
        self.args.iter().any(|a| a.contains(DIR_PLACEHOLDER))
    }

    /// The arguments for `dir`.
    pub fn args_for(&self, dir: &Path) -> Vec<OsString> {
        if !self.has_placeholder() {
            let mut v: Vec<OsString> = self.args.iter().map(OsString::from).collect();
            v.push(dir.as_os_str().to_owned());
            return v;
        }
        self.args
            .iter()
            .map(|a| {
                if a == DIR_PLACEHOLDER {
                    dir.as_os_str().to_owned()
                } else if a.contains(DIR_PLACEHOLDER) {
                    OsString::from(a.replace(DIR_PLACEHOLDER, &dir.to_string_lossy()))
                } else {
                    OsString::from(a)
                }
            })
            .collect()
    }

    /// A `std::process::Command` for `dir`.
    pub fn command_for(&self, dir: &Path) -> Command {
        let mut c = Command::new(&self.program);
        c.args(self.args_for(dir));
        c
    }

    /// The command as one shell line for `dir` (quoted).
    pub fn shell_line(&self, dir: &Path) -> Result<String, SchedulerError> {
        let d = path_text(dir)?;
        Ok(self.shell_words(&shell_quote(d)))
    }

    /// The program and its arguments as one shell line, with no directory (for a
    /// command that is not a point's).
    pub fn plain_shell_line(&self) -> String {
        let mut words = vec![shell_quote(&self.program.to_string_lossy())];
        words.extend(self.args.iter().map(|a| shell_quote(a)));
        words.join(" ")
    }

    /// The command as shell words with `dir_expr` (already shell syntax, e.g.
    /// `"$POINT_DIR"`) in place of the directory.
    fn shell_words(&self, dir_expr: &str) -> String {
        let mut words = vec![shell_quote(&self.program.to_string_lossy())];
        if self.has_placeholder() {
            for a in &self.args {
                if a == DIR_PLACEHOLDER {
                    words.push(dir_expr.to_string());
                } else if a.contains(DIR_PLACEHOLDER) {
                    let parts: Vec<String> =
                        a.split(DIR_PLACEHOLDER).map(shell_quote_part).collect();
                    words.push(parts.join(dir_expr));
                } else {
                    words.push(shell_quote(a));
                }
            }
        } else {
            words.extend(self.args.iter().map(|a| shell_quote(a)));
            words.push(dir_expr.to_string());
        }
        words.join(" ")
    }
}

/// Quotes a piece of a word (may be empty) so it can be glued to other pieces.
fn shell_quote_part(s: &str) -> String {
    if s.is_empty() {
        String::new()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Batch {
    /// The study directory (SLURM files go to `study_dir/slurm`).
    pub study_dir: PathBuf,
    /// Point directories, in run order.
    pub points: Vec<PathBuf>,
    /// The command for one point.
    pub command: PointCommand,
}

impl Batch {
    /// A batch.
    pub fn new(study_dir: impl Into<PathBuf>, points: Vec<PathBuf>, command: PointCommand) -> Self {
        Self {
            study_dir: study_dir.into(),
            points,
            command,
        }
    }
}

/// How a point's command ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PointStatus {
    /// Exit status 0.
    Succeeded,
    /// Non-zero exit status, or killed by a signal (`code` None).
    Failed {
        /// Exit code.
        code: Option<i32>,
    },
    /// The command could not be started.
    NotStarted {
        /// Why.
        message: String,
    },
}

/// Result of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointOutcome {
    /// Point directory.
    pub dir: PathBuf,
    /// How it ended.
    pub status: PointStatus,
    /// Wall time in seconds.
    pub elapsed_s: f64,
    /// Where its output went.
    pub log: PathBuf,
}

impl PointOutcome {
    /// Whether it succeeded.
    pub fn succeeded(&self) -> bool {
        self.status == PointStatus::Succeeded
    }
}

/// Sent once per finished point.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Points finished so far, including this one.
    pub finished: usize,
    /// Points in the batch.
    pub total: usize,
    /// This point's outcome.
    pub outcome: &'a PointOutcome,
}

impl Progress<'_> {
    /// A progress line, e.g. `[3/15] ms0.5_mr0_mt0 ok in 12.3 s`.
    pub fn line(&self) -> String {
        let name = self
            .outcome
            .dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.outcome.dir.display().to_string());
        let what = match &self.outcome.status {
            PointStatus::Succeeded => "ok".to_string(),
            PointStatus::Failed { code: Some(c) } => format!("FAILED (exit {c})"),
            PointStatus::Failed { code: None } => "FAILED (killed by a signal)".to_string(),
            PointStatus::NotStarted { message } => format!("NOT STARTED ({message})"),
        };
        let log = if self.outcome.succeeded() {
            String::new()
        } else {
            format!("; see {}", self.outcome.log.display())
        };
        format!(
            "[{}/{}] {name} {what} in {:.1} s{log}",
            self.finished, self.total, self.outcome.elapsed_s
        )
    }
}

/// What a scheduler did.
#[derive(Debug, Clone, PartialEq)]
pub enum RunReport {
    /// Every point ran here; outcomes in batch order.
    Completed {
        /// One per point.
        outcomes: Vec<PointOutcome>,
    },
    /// Submitted to a queue.
    Submitted {
        /// The queue's job id.
        job_id: String,
        /// The job script.
        script: PathBuf,
        /// The list file.
        list: PathBuf,
        /// Number of array tasks.
        n_tasks: usize,
        /// The collect job's id, when one was submitted.
        collect_job: Option<String>,
    },
    /// Prepared; a person must submit it.
    Manual {
        /// The job script, if one was written.
        script: Option<PathBuf>,
        /// The list file, if one was written.
        list: Option<PathBuf>,
        /// Number of tasks.
        n_tasks: usize,
        /// What to do.
        instructions: String,
    },
}

/// Runs a batch of points (see the module doc for how to add one).
pub trait Scheduler {
    /// Short name (`local`, `slurm`).
    fn name(&self) -> &'static str;

    /// Runs or submits `batch`, calling `progress` once per point that finishes here.
    fn run(
        &self,
        batch: &Batch,
        progress: &mut dyn FnMut(&Progress<'_>),
    ) -> Result<RunReport, SchedulerError>;
}

/// Child processes on this machine, at most `jobs` at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Local {
    /// Concurrent points (≥ 1).
    pub jobs: usize,
}

fn unix_time() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

fn run_one(dir: &Path, cmd: &PointCommand) -> PointOutcome {
    let log = dir.join(POINT_LOG);
    let start = Instant::now();
    let not_started = |message: String| PointOutcome {
        dir: dir.to_path_buf(),
        status: PointStatus::NotStarted { message },
        elapsed_s: start.elapsed().as_secs_f64(),
        log: log.clone(),
    };
    let file = fs::OpenOptions::new().create(true).append(true).open(&log);
    let mut file = match file {
        Ok(f) => f,
        Err(e) => return not_started(format!("cannot open {}: {e}", log.display())),
    };
    let _ = writeln!(
        file,
        "=== {} started at unix time {} ===",
        cmd.program.display(),
        unix_time()
    );
    let (out, err) = match (file.try_clone(), file.try_clone()) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => return not_started(format!("cannot share the log: {e}")),
    };
    let status = cmd
        .command_for(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::from(out))
        .stderr(Stdio::from(err))
        .status();
    match status {
        Err(e) => not_started(format!("{}: {e}", cmd.program.display())),
        Ok(s) => PointOutcome {
            dir: dir.to_path_buf(),
            status: if s.success() {
                PointStatus::Succeeded
            } else {
                PointStatus::Failed { code: s.code() }
            },
            elapsed_s: start.elapsed().as_secs_f64(),
            log,
        },
    }
}

impl Scheduler for Local {
    fn name(&self) -> &'static str {
        "local"
    }

    /// Runs every point, `jobs` at a time, in batch order; a point's stdout and stderr
    /// are appended to `<dir>/point.log`. Returns when all have finished.
    fn run(
        &self,
        batch: &Batch,
        progress: &mut dyn FnMut(&Progress<'_>),
    ) -> Result<RunReport, SchedulerError> {
        if batch.points.is_empty() {
            return Err(SchedulerError::NoPoints);
        }
        if self.jobs == 0 {
            return Err(SchedulerError::Option("jobs must be at least 1".into()));
        }
        let n = batch.points.len();
        let next = AtomicUsize::new(0);
        let (tx, rx) = mpsc::channel::<(usize, PointOutcome)>();
        let mut outcomes: Vec<Option<PointOutcome>> = vec![None; n];
        std::thread::scope(|s| {
            for _ in 0..self.jobs.min(n) {
                let tx = tx.clone();
                let next = &next;
                s.spawn(move || loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= n {
                        break;
                    }
                    let o = run_one(&batch.points[i], &batch.command);
                    if tx.send((i, o)).is_err() {
                        break;
                    }
                });
            }
            drop(tx);
            for (k, (i, o)) in rx.into_iter().enumerate() {
                progress(&Progress {
                    finished: k + 1,
                    total: n,
                    outcome: &o,
                });
                outcomes[i] = Some(o);
            }
        });
        Ok(RunReport::Completed {
            outcomes: outcomes
                .into_iter()
                .map(|o| o.expect("every point reports once"))
                .collect(),
        })
    }
}

/// A SLURM job array, one task per point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Slurm {
    /// `--partition`, if any.
    pub partition: Option<String>,
    /// `--time`, e.g. `12:00:00` or `2-00:00:00`.
    pub time_limit: String,
    /// `--cpus-per-task`.
    pub cpus_per_task: u32,
    /// `--ntasks`: MPI ranks per point (1: the point runs as one process;
    /// more: its cell is split over that many ranks, started by `srun`).
    pub ranks: u32,
    /// `srun --mpi=` plugin for more than one rank (`pmix` for Open MPI).
    pub srun_mpi: String,
    /// `--mem`, e.g. `4G`.
    pub mem: String,
    /// `--account`, if any.
    pub account: Option<String>,
    /// A command submitted as a second job that starts when every array task has
    /// ended (`--dependency=afterany`), e.g. `granum study --collect`.
    pub collect: Option<PointCommand>,
}

/// Time limit of the collect job.
pub const COLLECT_TIME: &str = "01:00:00";
/// Memory of the collect job.
pub const COLLECT_MEM: &str = "2G";

fn check_token(what: &str, v: &str) -> Result<(), SchedulerError> {
    if v.is_empty()
        || v.chars()
            .any(|c| c.is_whitespace() || c == '#' || c == '\'' || c == '"')
    {
        return Err(SchedulerError::Option(format!(
            "{what} `{v}` must be non-empty without spaces or quotes"
        )));
    }
    Ok(())
}

/// The file `name` in the first directory of `search_path` (PATH syntax) where it is
/// an executable file.
pub fn find_in_path(name: &str, search_path: &OsStr) -> Option<PathBuf> {
    std::env::split_paths(search_path)
        .map(|d| d.join(name))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    fs::metadata(p)
        .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        .unwrap_or(false)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}

fn absolute(p: &Path) -> Result<PathBuf, SchedulerError> {
    std::path::absolute(p).map_err(io_err(p))
}

impl Slurm {
    fn validate(&self) -> Result<(), SchedulerError> {
        check_token("time limit", &self.time_limit)?;
        check_token("mem", &self.mem)?;
        if self.ranks == 0 {
            return Err(SchedulerError::Option("ranks must be at least 1".into()));
        }
        check_token("srun mpi plugin", &self.srun_mpi)?;
        if self.cpus_per_task == 0 {
            return Err(SchedulerError::Option(
                "cpus_per_task must be at least 1".into(),
            ));
        }
        if let Some(p) = &self.partition {
            check_token("partition", p)?;
        }
        if let Some(a) = &self.account {
            check_token("account", a)?;
        }
        Ok(())
    }

    /// The job-array script for `n_tasks` points listed in `list` (absolute paths),
    /// with SLURM's own output going to `log_dir` (omitted if the path has spaces).
    pub fn script(
        &self,
        n_tasks: usize,
        list: &Path,
        log_dir: &Path,
        command: &PointCommand,
    ) -> Result<String, SchedulerError> {
        self.validate()?;
        if n_tasks == 0 {
            return Err(SchedulerError::NoPoints);
        }
        let list = path_text(list)?;
        let log_dir = path_text(log_dir)?;
        let mut s = String::from("#!/bin/bash\n");
        s += "#SBATCH --job-name=granum-study\n";
        s += &format!("#SBATCH --array=0-{}\n", n_tasks - 1);
        s += &self.request_lines(
            &self.time_limit,
            self.ranks,
            self.cpus_per_task,
            &self.mem,
            log_dir,
            "%A_%a.out",
        );
        s += "#SBATCH --requeue\n";
        s += "#\n# Written by granum: task k runs the point directory on line k + 1 of the list.\n";
        s += "set -euo pipefail\n";
        s += &format!("LIST={}\n", shell_quote(list));
        s += "TASK=\"${SLURM_ARRAY_TASK_ID:?run this script with sbatch (SLURM_ARRAY_TASK_ID is not set)}\"\n";
        s += "POINT_DIR=\"$(sed -n \"$((TASK + 1))p\" \"$LIST\")\"\n";
        s += "if [ -z \"$POINT_DIR\" ]; then\n";
        s += "  echo \"granum: no point for array task $TASK in $LIST\" >&2\n";
        s += "  exit 2\n";
        s += "fi\n";
        s += "export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n";
        s += "START=\"$(date +%s)\"\n";
        s += &format!(
            "echo \"=== slurm task $TASK (job ${{SLURM_ARRAY_JOB_ID:-?}}, restart ${{SLURM_RESTART_COUNT:-0}}) on ${{HOSTNAME:-?}} at unix time $START ===\" >> \"$POINT_DIR/{POINT_LOG}\"\n"
        );
        s += "RC=0\n";
        // more than one rank: srun starts them, one MPI process each
        let launch = if self.ranks > 1 {
            format!(
                "srun --mpi={} --ntasks={} --cpus-per-task={} --kill-on-bad-exit=1 ",
                self.srun_mpi, self.ranks, self.cpus_per_task
            )
        } else {
            String::new()
        };
        s += &format!(
            "{launch}{} >> \"$POINT_DIR/{POINT_LOG}\" 2>&1 || RC=$?\n",
            command.shell_words("\"$POINT_DIR\"")
        );
        s += &format!(
            "echo \"job=${{SLURM_ARRAY_JOB_ID:-?}} task=$TASK exit=$RC start=$START end=$(date +%s) host=${{HOSTNAME:-?}}\" > \"$POINT_DIR/{}\"\n",
            granum_run::rundir::TASK_RECORD
        );
        s += &format!(
            "[ \"$RC\" = 0 ] || echo \"=== slurm task $TASK: the point's command failed with exit $RC ===\" >> \"$POINT_DIR/{POINT_LOG}\"\n"
        );
        s += "exit \"$RC\"\n";
        Ok(s)
    }

    /// The `#SBATCH` lines of a request (time, CPUs, memory, partition, account,
    /// output file `log_dir/pattern`).
    fn request_lines(
        &self,
        time: &str,
        tasks: u32,
        cpus: u32,
        mem: &str,
        log_dir: &str,
        pattern: &str,
    ) -> String {
        let mut s = format!("#SBATCH --time={time}\n");
        s += &format!("#SBATCH --ntasks={tasks}\n");
        s += &format!("#SBATCH --cpus-per-task={cpus}\n");
        s += &format!("#SBATCH --mem={mem}\n");
        if let Some(p) = &self.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        if let Some(a) = &self.account {
            s += &format!("#SBATCH --account={a}\n");
        }
        if log_dir.chars().any(char::is_whitespace) {
            s += "# (SLURM output stays in the submission directory: the log path has spaces)\n";
        } else {
            s += &format!("#SBATCH --output={log_dir}/{pattern}\n");
        }
        s
    }

    /// The collect job's script: runs `command` once (its output in `log_dir`).
    pub fn collect_script(
        &self,
        log_dir: &Path,
        command: &PointCommand,
    ) -> Result<String, SchedulerError> {
        self.validate()?;
        let log_dir = path_text(log_dir)?;
        let mut s = String::from("#!/bin/bash\n");
        s += "#SBATCH --job-name=granum-collect\n";
        s += &self.request_lines(COLLECT_TIME, 1, 1, COLLECT_MEM, log_dir, "collect_%j.out");
        s += "#\n# Written by granum: builds the table, fit and report once the array has ended\n";
        s += "# (submitted with --dependency=afterany on the array).\n";
        s += "set -euo pipefail\n";
        s += &format!("exec {}\n", command.plain_shell_line());
        Ok(s)
    }

    /// What a submission for `n_points` points of `study_dir` would ask for, without
    /// writing or submitting anything: the `#SBATCH` lines of the array script
    /// (points run by `command`) and of the collect job, and the sbatch commands.
    pub fn preview(
        &self,
        n_points: usize,
        study_dir: &Path,
        command: &PointCommand,
    ) -> Result<String, SchedulerError> {
        let dir = absolute(&study_dir.join(SLURM_DIR))?;
        let logs = dir.join("logs");
        let array = self.script(n_points, &dir.join(SLURM_LIST), &logs, command)?;
        let sbatch = |t: &str| -> String {
            t.lines()
                .filter(|l| l.starts_with("#SBATCH"))
                .map(|l| format!("  {l}\n"))
                .collect()
        };
        let mut s = format!(
            "\nSLURM job array ({n_points} tasks), {}/{SLURM_SCRIPT}:\n{}",
            dir.display(),
            sbatch(&array)
        );
        if let Some(c) = &self.collect {
            let collect = self.collect_script(&logs, c)?;
            s += &format!(
                "\ncollect job, {}/{SLURM_COLLECT_SCRIPT}:\n{}",
                dir.display(),
                sbatch(&collect)
            );
        }
        s += &format!("\nsubmitted as:\n  sbatch --parsable {SLURM_SCRIPT}\n");
        if self.collect.is_some() {
            s += &format!(
                "  sbatch --parsable --dependency=afterany:<array job id> {SLURM_COLLECT_SCRIPT}\n"
            );
        }
        Ok(s)
    }

    /// Writes `study_dir/slurm/points.txt`, `study_dir/slurm/array.sh` and, with a
    /// collect command, `study_dir/slurm/collect.sh` (executable), and creates the log
    /// folder. Returns (script, list).
    pub fn write_files(&self, batch: &Batch) -> Result<(PathBuf, PathBuf), SchedulerError> {
        if batch.points.is_empty() {
            return Err(SchedulerError::NoPoints);
        }
        self.validate()?;
        let dir = absolute(&batch.study_dir.join(SLURM_DIR))?;
        let logs = dir.join("logs");
        fs::create_dir_all(&logs).map_err(io_err(&logs))?;
        let mut list = String::new();
        for p in &batch.points {
            let a = absolute(p)?;
            list.push_str(path_text(&a)?);
            list.push('\n');
        }
        let list_path = dir.join(SLURM_LIST);
        fs::write(&list_path, list).map_err(io_err(&list_path))?;
        let script = self.script(batch.points.len(), &list_path, &logs, &batch.command)?;
        let script_path = dir.join(SLURM_SCRIPT);
        write_executable(&script_path, &script)?;
        if let Some(c) = &self.collect {
            let text = self.collect_script(&logs, c)?;
            write_executable(&dir.join(SLURM_COLLECT_SCRIPT), &text)?;
        }
        Ok((script_path, list_path))
    }

    /// Writes the files and submits them with the `sbatch` found in `search_path`
    /// (PATH syntax); without one, returns instructions to submit by hand.
    pub fn run_with_search_path(
        &self,
        batch: &Batch,
        search_path: &OsStr,
    ) -> Result<RunReport, SchedulerError> {
        let (script, list) = self.write_files(batch)?;
        let n_tasks = batch.points.len();
        let Some(sbatch) = find_in_path("sbatch", search_path) else {
            let instructions = format!(
                "sbatch was not found on PATH. Copy the study directory to the cluster if needed and submit the {n_tasks}-task job array with:\n    cd {} && sbatch {}\nEach task runs one point listed in {}; afterwards collect the results with `granum study --collect`.",
                shell_quote(&script.parent().unwrap_or(Path::new(".")).to_string_lossy()),
                shell_quote(&script.to_string_lossy()),
                list.display()
            );
            return Ok(RunReport::Manual {
                script: Some(script),
                list: Some(list),
                n_tasks,
                instructions,
            });
        };
        let job_id = submit(&sbatch, &script, &[])?;
        let collect_job = match &self.collect {
            None => None,
            Some(_) => {
                let c = script.with_file_name(SLURM_COLLECT_SCRIPT);
                Some(submit(
                    &sbatch,
                    &c,
                    &[format!("--dependency=afterany:{job_id}")],
                )?)
            }
        };
        Ok(RunReport::Submitted {
            job_id,
            script,
            list,
            n_tasks,
            collect_job,
        })
    }
}

fn write_executable(path: &Path, text: &str) -> Result<(), SchedulerError> {
    fs::write(path, text).map_err(io_err(path))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        fs::set_permissions(path, fs::Permissions::from_mode(0o755)).map_err(io_err(path))?;
    }
    Ok(())
}

/// Runs `sbatch --parsable [extra] script` in the script's folder; returns the job id.
fn submit(sbatch: &Path, script: &Path, extra: &[String]) -> Result<String, SchedulerError> {
    let out = Command::new(sbatch)
        .arg("--parsable")
        .args(extra)
        .arg(script)
        .current_dir(script.parent().unwrap_or(Path::new(".")))
        .stdin(Stdio::null())
        .output()
        .map_err(io_err(sbatch))?;
    if !out.status.success() {
        return Err(SchedulerError::Submit {
            status: out.status.to_string(),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    // `--parsable` prints `jobid` or `jobid;cluster`, possibly after other lines.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let job_id = stdout
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .and_then(|l| l.split(';').next())
        .unwrap_or("")
        .to_string();
    if job_id.is_empty() {
        return Err(SchedulerError::Submit {
            status: out.status.to_string(),
            stderr: "sbatch printed no job id".into(),
        });
    }
    Ok(job_id)
}

impl Scheduler for Slurm {
    fn name(&self) -> &'static str {
        "slurm"
    }

    /// Writes the job array and submits it when `sbatch` is on PATH; `progress` is not
    /// called (the points finish on the cluster).
    fn run(
        &self,
        batch: &Batch,
        _progress: &mut dyn FnMut(&Progress<'_>),
    ) -> Result<RunReport, SchedulerError> {
        let path = std::env::var_os("PATH").unwrap_or_default();
        self.run_with_search_path(batch, &path)
    }
}
