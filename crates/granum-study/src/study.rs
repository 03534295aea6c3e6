//! The steps of a study run from the command line, without any display: the
//! scenario of each point, running one point under its lock, the shared beds,
//! the selection and what is left of it to run, how the points share the cores,
//! the SLURM request and the study's status.
//!
//! The command-line front end calls these in order and prints between them;
//! the commands it hands to the schedulers (its own `run-point` and
//! `study --collect`) are its business.

use granum_run::rundir::RunDir;
use std::path::{Path, PathBuf};

use granum_io::scenario::{Scenario, ScenarioError};

use crate::layout::{choose_split, Split};
use crate::lock::{DirLock, LockError, POINT_LOCK};
use crate::point::PointError;
use crate::report::ReportError;
use crate::scheduler::{PointCommand, SchedulerError, Slurm};
use crate::sizing::{job_size, JobSize, Limit, SizingError};
use crate::status::StudyStatus;
use crate::study_record::{RecordError, StudyRecord, Submission};
use granum_analysis::Metrics;
use granum_campaign::{
    replica_dir, Campaign, CampaignError, NamedPoint, Plan, PointParams, Preset, BED_DIR,
    PARAMS_FILE,
};
use granum_run::run::{ProgressInfo, RunOptions};

/// Errors of the study's steps.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A plan, a point's files or the table.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// Another process holds a lock, or it cannot be taken.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The study record.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// Writing or submitting the scheduler's files.
    #[error(transparent)]
    Scheduler(#[from] SchedulerError),
    /// Sizing the SLURM request.
    #[error(transparent)]
    Sizing(#[from] SizingError),
    /// Building the table and the report.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A scenario or preset.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The study directory could not be created.
    #[error("creating {path}: {source}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A point's run failed.
    #[error("point {dir}: {source}")]
    Point {
        /// The point directory.
        dir: PathBuf,
        /// Cause.
        source: PointError,
    },
    /// A shared bed could not be made.
    #[error("shared bed {dir}: {source}")]
    Bed {
        /// The bed directory.
        dir: PathBuf,
        /// Cause.
        source: PointError,
    },
    /// A point starts from a shared bed that is not there.
    #[error(
        "{params}: the shared bed {bed} does not exist (run the study with --shared-bed to make it)"
    )]
    MissingBed {
        /// The point's `params.json`.
        params: PathBuf,
        /// The stage file it names.
        bed: PathBuf,
    },
    /// `--status` on a directory without a readable study record.
    #[error(
        "{dir} is not a study directory started by this version (no readable study.json): {source}"
    )]
    NotAStudy {
        /// The directory.
        dir: PathBuf,
        /// Why the record could not be read.
        source: RecordError,
    },
}

/// Creates the study directory `out` if needed and takes its lock
/// ([`crate::lock::STUDY_LOCK`]): refused while another `granum study` runs on it.
pub fn lock_study(out: &Path) -> Result<DirLock, StudyError> {
    std::fs::create_dir_all(out).map_err(|source| StudyError::CreateDir {
        path: out.to_path_buf(),
        source,
    })?;
    Ok(DirLock::study(out)?)
}

/// The scenario of one point: the cell of the study preset with the point's
/// friction, named after the point directory; replica r runs with seed + r
/// (fresh walls and fill).
pub fn point_scenario(preset: Preset, params: &PointParams) -> Scenario {
    let mut s = preset.cell().scenario();
    let f = params.friction();
    s.contact.mu_s = f.mu_s.as_f64();
    s.contact.mu_r = f.mu_r.as_f64();
    s.contact.mu_t = f.mu_t.as_f64();
    s.name = params.dir.clone();
    s.seed += u64::from(params.replica);
    s
}

/// One point of a study directory, read from its `params.json`, ready to run.
#[derive(Debug, Clone)]
pub struct PointJob {
    /// The point directory.
    pub dir: PathBuf,
    /// Its parameters.
    pub params: PointParams,
    /// Its scenario ([`point_scenario`]).
    pub scenario: Scenario,
    /// The shared bed its shear starts from, if any.
    pub from: Option<PathBuf>,
}

impl PointJob {
    /// Reads the point in `dir` of a study with `preset`; a shared bed it names
    /// must exist.
    pub fn load(dir: &Path, preset: Preset) -> Result<Self, StudyError> {
        let params = PointParams::read(dir)?;
        let scenario = point_scenario(preset, &params);
        let from = params.bed.as_ref().map(|b| dir.join(b));
        if let Some(f) = &from {
            if !f.is_file() {
                return Err(StudyError::MissingBed {
                    params: dir.join(PARAMS_FILE),
                    bed: f.clone(),
                });
            }
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            params,
            scenario,
            from,
        })
    }

    /// Takes the point's lock ([`POINT_LOCK`]): refused while another process
    /// runs the point.
    pub fn lock(&self) -> Result<DirLock, StudyError> {
        Ok(DirLock::point(&self.dir)?)
    }

    /// Runs the point (resuming what exists) on `threads` threads, under `lock`
    /// (from [`PointJob::lock`]), with progress and notices for the user and
    /// a stop flag (`RunOptions::cancel`); its metrics, None when the run
    /// stopped early.
    /// On several `ranks` (every rank calls it alike), rank 0 holds the
    /// lock and the others pass None.
    pub fn run<'a>(
        &self,
        lock: Option<&DirLock>,
        threads: usize,
        progress: Option<&'a mut dyn FnMut(&ProgressInfo)>,
        notice: Option<&'a mut dyn FnMut(&str)>,
        cancel: Option<&'a std::sync::atomic::AtomicBool>,
        ranks: granum_run::engine::Ranks,
    ) -> Result<Option<Metrics>, StudyError> {
        debug_assert!(lock.is_none_or(|l| l.path() == self.dir.join(POINT_LOCK)));
        debug_assert_eq!(lock.is_some(), ranks.writes());
        let opts = RunOptions {
            threads,
            progress,
            notice,
            cancel,
            from: self.from.clone(),
            ranks,
            ..Default::default()
        };
        crate::point::run_point(&self.dir, &self.scenario, opts).map_err(|source| {
            StudyError::Point {
                dir: self.dir.clone(),
                source,
            }
        })
    }
}

/// The scenario of the shared bed of replica `replica`: the reference point
/// (μ_s = 0.5, μ_r = μ_t = 0) with the replica's seed.
pub fn shared_bed_scenario(preset: Preset, replica: u32) -> Scenario {
    let mut scn = preset.cell().scenario();
    scn.contact.mu_s = 0.5;
    scn.contact.mu_r = 0.0;
    scn.contact.mu_t = 0.0;
    scn.seed += u64::from(replica);
    scn.name = format!("shared bed, replica {}", replica + 1);
    scn
}

/// Makes the shared beds (walls and fill, [`shared_bed_scenario`]) of every replica
/// of the study in `out` that has none yet, calling `starting` with each bed's
/// directory before making it.
pub fn prepare_shared_beds(
    out: &Path,
    preset: Preset,
    replicas: u32,
    threads: usize,
    starting: &mut dyn FnMut(&Path),
) -> Result<(), StudyError> {
    for r in 0..replicas.max(1) {
        let bed = replica_dir(out, r).join(BED_DIR);
        if RunDir::new(&bed)
            .stage_file(granum_run::cell::Stage::Fill)
            .is_file()
        {
            continue;
        }
        starting(&bed);
        let opts = RunOptions {
            threads,
            ..Default::default()
        };
        crate::point::prepare_bed(&bed, &shared_bed_scenario(preset, r), opts).map_err(
            |source| StudyError::Bed {
                dir: bed.clone(),
                source,
            },
        )?;
    }
    Ok(())
}

/// The point directory names (in run order) of the distinct points that a
/// selection asks for: those with a member among `points` or in one of
/// `campaigns` (both empty: all).
pub fn select(
    plan: &Plan,
    points: &[NamedPoint],
    campaigns: &[Campaign],
) -> Result<Vec<String>, CampaignError> {
    Ok(plan
        .select(points, campaigns)?
        .into_iter()
        .map(|d| d.dir_name())
        .collect())
}

/// Writes every point directory of every replica ([`Plan::write_point_dirs_with`]).
pub fn write_point_dirs(
    plan: &Plan,
    out: &Path,
    replicas: u32,
    shared_bed: bool,
) -> Result<(), CampaignError> {
    for r in 0..replicas.max(1) {
        plan.write_point_dirs_with(&replica_dir(out, r), r, shared_bed)?;
    }
    Ok(())
}

/// The directories of the selected points, of every replica, that have no
/// results yet, replica by replica in run order.
pub fn pending_points(plan: &Plan, out: &Path, replicas: u32, selected: &[String]) -> Vec<PathBuf> {
    (0..replicas.max(1))
        .flat_map(|r| {
            let dir = replica_dir(out, r);
            plan.pending(&dir)
                .into_iter()
                .filter(|d| selected.contains(&d.dir_name()))
                .map(|d| plan.point_dir(&dir, d))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The last components of `dirs` (the point directory names).
pub fn dir_names(dirs: &[PathBuf]) -> Vec<String> {
    dirs.iter()
        .filter_map(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect()
}

/// How `n_runs` runs of `preset` share this machine's cores under the local
/// scheduler (`jobs` and `threads` override; see [`choose_split`]).
pub fn local_split(
    preset: Preset,
    n_runs: usize,
    jobs: Option<usize>,
    threads: Option<usize>,
) -> Split {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    choose_split(
        preset.cell().scenario().n_flow(),
        n_runs,
        cores,
        jobs,
        threads,
    )
}

/// One point per SLURM task on `threads` threads (default 1).
pub fn slurm_split(threads: Option<usize>) -> Split {
    Split {
        jobs: 1,
        threads: threads.unwrap_or(1),
        why: "one SLURM task per point".into(),
    }
}

/// What a SLURM submission should ask for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    /// Threads (CPUs) per task (default 1).
    pub threads: Option<usize>,
    /// Time limit per task.
    pub time: Limit,
    /// Memory per task.
    pub mem: Limit,
    /// Engine speed for an `auto` time, particle-steps/s per task (None: measured).
    pub speed: Option<f64>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// MPI ranks per point (1: one process).
    pub ranks: u32,
    /// `srun --mpi=` plugin when `ranks` > 1.
    pub srun_mpi: String,
}

/// A sized SLURM request.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmRequest {
    /// The job array's settings.
    pub slurm: Slurm,
    /// Threads per task.
    pub threads: usize,
    /// The engine speed used (None when neither the time nor the speed was needed).
    pub speed: Option<f64>,
    /// Whether that speed was measured here ([`crate::sizing::measure_speed`]).
    pub speed_measured: bool,
    /// The sizing model's estimate for one point.
    pub size: JobSize,
}

/// Sizes the SLURM request for the points of `preset`: CPUs from the threads,
/// memory and time from the preset's scenario ([`crate::sizing`]) unless given;
/// `collect` is the command of the collect job.
pub fn slurm_request(
    preset: Preset,
    o: &SlurmOptions,
    collect: PointCommand,
) -> Result<SlurmRequest, SizingError> {
    let scn = preset.cell().scenario();
    let threads = o.threads.unwrap_or(1).max(1);
    let auto_time = o.time == Limit::Auto;
    let (speed, speed_measured) = match o.speed {
        Some(v) => (Some(v), false),
        None if auto_time => (Some(crate::sizing::measure_speed(threads)), true),
        None => (None, false),
    };
    let size = job_size(&scn, threads, speed.unwrap_or(1e6))?;
    let time_limit = o.time.or_else(|| crate::sizing::slurm_time(size.time_s));
    // every rank holds a copy of the whole cell (it reads the cell whole
    // between engine calls), so a job needs the memory once per rank; the
    // time limit stays one process's (an upper bound)
    let ranks = o.ranks.max(1);
    let mem = o
        .mem
        .or_else(|| crate::sizing::slurm_mem(size.mem_mib * ranks as u64));
    Ok(SlurmRequest {
        slurm: Slurm {
            partition: o.partition.clone(),
            time_limit,
            cpus_per_task: threads as u32,
            ranks,
            srun_mpi: if o.srun_mpi.is_empty() {
                "pmix".into()
            } else {
                o.srun_mpi.clone()
            },
            mem,
            account: o.account.clone(),
            collect: Some(collect),
        },
        threads,
        speed,
        speed_measured,
        size,
    })
}

impl SlurmRequest {
    /// The study record's entry for the submitted array `job_id` of `points`.
    pub fn submission(
        &self,
        job_id: &str,
        collect_job: Option<&str>,
        points: Vec<String>,
    ) -> Submission {
        Submission {
            scheduler: "slurm".into(),
            array_job: job_id.to_string(),
            collect_job: collect_job.map(str::to_string),
            points,
            submitted_unix: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
            cpus_per_task: self.slurm.cpus_per_task,
            ranks: self.slurm.ranks,
            mem: self.slurm.mem.clone(),
            time_limit: self.slurm.time_limit.clone(),
            speed: self.speed,
        }
    }
}

/// The status of the study in `dir` (its record says the preset and the
/// selection), asking SLURM about submitted tasks.
pub fn status(dir: &Path) -> Result<StudyStatus, StudyError> {
    let record = StudyRecord::read(dir).map_err(|source| StudyError::NotAStudy {
        dir: dir.to_path_buf(),
        source,
    })?;
    let preset: Preset = record.preset.parse()?;
    let plan = Plan::new(preset);
    Ok(crate::status::study_status(
        dir,
        &record,
        &plan,
        &preset.cell().scenario(),
        &crate::status::SlurmQueue,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_scenarios_carry_friction_name_and_replica_seed() {
        let plan = Plan::new(Preset::Smoke);
        let mut params = plan.run_order()[1].params();
        let s = point_scenario(Preset::Smoke, &params);
        let f = params.friction();
        assert_eq!(s.contact.mu_s, f.mu_s.as_f64());
        assert_eq!(s.contact.mu_r, f.mu_r.as_f64());
        assert_eq!(s.contact.mu_t, f.mu_t.as_f64());
        assert_eq!(s.name, params.dir);
        params.replica = 2;
        let r = point_scenario(Preset::Smoke, &params);
        assert_eq!(r.seed, s.seed + 2);
        assert_eq!(shared_bed_scenario(Preset::Smoke, 1).seed, s.seed + 1);
    }

    #[test]
    fn a_missing_bed_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let plan = Plan::new(Preset::Smoke);
        write_point_dirs(&plan, tmp.path(), 1, true).unwrap();
        let dir = plan.point_dir(tmp.path(), &plan.run_order()[0]);
        let e = PointJob::load(&dir, Preset::Smoke).unwrap_err();
        assert!(matches!(e, StudyError::MissingBed { .. }), "{e}");
        assert!(e.to_string().contains("--shared-bed"), "{e}");
        let pending = pending_points(&plan, tmp.path(), 2, &select(&plan, &[], &[]).unwrap());
        assert_eq!(pending.len(), 2 * plan.distinct_count());
    }

    #[test]
    fn given_limits_are_kept_and_auto_ones_sized() {
        let collect = PointCommand::new("granum", ["study", "--collect"]);
        let o = SlurmOptions {
            threads: Some(2),
            time: Limit::Given("01:00:00".into()),
            speed: None,
            ..Default::default()
        };
        let r = slurm_request(Preset::Smoke, &o, collect.clone()).unwrap();
        assert_eq!(r.slurm.time_limit, "01:00:00");
        assert_eq!(r.speed, None, "no speed needed for a given time");
        assert_eq!(r.slurm.cpus_per_task, 2);
        assert_eq!(r.slurm.mem, crate::sizing::slurm_mem(r.size.mem_mib));
        let o = SlurmOptions {
            speed: Some(1e6),
            ..Default::default()
        };
        let r = slurm_request(Preset::Smoke, &o, collect).unwrap();
        assert_eq!(r.slurm.time_limit, "00:10:00");
        assert!(!r.speed_measured);
        let sub = r.submission("7", Some("8"), vec!["p".into()]);
        assert_eq!(sub.array_job, "7");
        assert_eq!(sub.speed, Some(1e6));
        assert_eq!((r.slurm.ranks, sub.ranks), (1, 1));
    }

    #[test]
    fn a_point_on_several_ranks_asks_for_a_cell_copy_per_rank() {
        let collect = PointCommand::new("granum", ["study", "--collect"]);
        let o = SlurmOptions {
            speed: Some(1e6),
            ranks: 3,
            ..Default::default()
        };
        let r = slurm_request(Preset::Smoke, &o, collect).unwrap();
        assert_eq!((r.slurm.ranks, r.slurm.srun_mpi.as_str()), (3, "pmix"));
        assert_eq!(r.slurm.mem, crate::sizing::slurm_mem(3 * r.size.mem_mib));
        assert_eq!(r.submission("7", None, vec![]).ranks, 3);
    }
}
