//! `study.json`: what a study directory is (its preset, the points selected so far)
//! and every submission to a batch system (job ids, task order, request), so that
//! `granum study --status DIR` can tell each point's state without other input.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The record's file in the study directory.
pub const STUDY_RECORD: &str = "study.json";
/// Layout version of `study.json`.
pub const STUDY_RECORD_VERSION: u32 = 1;

fn one_rank() -> u32 {
    1
}

/// One submission of a job array.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// `slurm`.
    pub scheduler: String,
    /// The array's job id.
    pub array_job: String,
    /// The collect job's id, if one was submitted.
    pub collect_job: Option<String>,
    /// Point directory names, task k = entry k.
    pub points: Vec<String>,
    /// Unix time of the submission.
    pub submitted_unix: u64,
    /// The request per task.
    pub cpus_per_task: u32,
    /// MPI ranks per task (1 before ranks existed).
    #[serde(default = "one_rank")]
    pub ranks: u32,
    /// `--mem` per task.
    pub mem: String,
    /// `--time` per task.
    pub time_limit: String,
    /// Engine speed used for the time limit, particle-steps/s (None when given).
    pub speed: Option<f64>,
}

/// The contents of `study.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRecord {
    /// Layout version.
    pub format_version: u32,
    /// Preset name.
    pub preset: String,
    /// Selected point directory names, in the order first selected.
    pub selected: Vec<String>,
    /// Submissions, oldest first.
    #[serde(default)]
    pub submissions: Vec<Submission>,
}

/// Errors reading or writing the record.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: io::Error,
    },
    /// Not a study record.
    #[error("{path}: {source}")]
    Json {
        /// File.
        path: PathBuf,
        /// Cause.
        source: serde_json::Error,
    },
    /// Another preset's study.
    #[error("{path} holds a `{found}` study, not `{wanted}`; use another --out")]
    Preset {
        /// File.
        path: PathBuf,
        /// The record's preset.
        found: String,
        /// The preset asked for.
        wanted: String,
    },
}

impl StudyRecord {
    /// A new record.
    pub fn new(preset: &str) -> Self {
        Self {
            format_version: STUDY_RECORD_VERSION,
            preset: preset.to_string(),
            selected: Vec::new(),
            submissions: Vec::new(),
        }
    }

    /// Reads `study_dir/study.json`.
    pub fn read(study_dir: &Path) -> Result<Self, RecordError> {
        let path = study_dir.join(STUDY_RECORD);
        let text = fs::read_to_string(&path).map_err(|source| RecordError::Io {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| RecordError::Json { path, source })
    }

    /// Reads the record for `preset`, or a new one when there is none; a record of
    /// another preset is an error.
    pub fn open(study_dir: &Path, preset: &str) -> Result<Self, RecordError> {
        match Self::read(study_dir) {
            Ok(r) if r.preset == preset => Ok(r),
            Ok(r) => Err(RecordError::Preset {
                path: study_dir.join(STUDY_RECORD),
                found: r.preset,
                wanted: preset.to_string(),
            }),
            Err(RecordError::Io { source, .. }) if source.kind() == io::ErrorKind::NotFound => {
                Ok(Self::new(preset))
            }
            Err(e) => Err(e),
        }
    }

    /// Adds points to the selection (keeping the first order).
    pub fn select(&mut self, points: &[String]) {
        for p in points {
            if !self.selected.contains(p) {
                self.selected.push(p.clone());
            }
        }
    }

    /// The latest submission that ran `point`, with its task index.
    pub fn latest_task(&self, point: &str) -> Option<(&Submission, usize)> {
        self.submissions
            .iter()
            .rev()
            .find_map(|s| s.points.iter().position(|p| p == point).map(|k| (s, k)))
    }

    /// Writes the record (through a temporary file and a rename).
    pub fn write(&self, study_dir: &Path) -> Result<(), RecordError> {
        let path = study_dir.join(STUDY_RECORD);
        let tmp = study_dir.join(format!("{STUDY_RECORD}.tmp"));
        let json = serde_json::to_string_pretty(self).map_err(|source| RecordError::Json {
            path: path.clone(),
            source,
        })?;
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RecordError::Io { path, source }
        };
        fs::write(&tmp, json + "\n").map_err(io(&tmp))?;
        fs::rename(&tmp, &path).map_err(io(&path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_latest_task() {
        let d = tempfile::tempdir().unwrap();
        let mut r = StudyRecord::open(d.path(), "smoke").unwrap();
        r.select(&["a".into(), "b".into()]);
        r.select(&["b".into(), "c".into()]);
        assert_eq!(r.selected, ["a", "b", "c"]);
        let sub = |id: &str, pts: &[&str]| Submission {
            scheduler: "slurm".into(),
            array_job: id.into(),
            collect_job: None,
            points: pts.iter().map(|s| s.to_string()).collect(),
            submitted_unix: 0,
            cpus_per_task: 1,
            ranks: 1,
            mem: "256M".into(),
            time_limit: "00:10:00".into(),
            speed: Some(1e6),
        };
        r.submissions.push(sub("10", &["a", "b", "c"]));
        r.submissions.push(sub("12", &["c"]));
        r.write(d.path()).unwrap();
        let back = StudyRecord::open(d.path(), "smoke").unwrap();
        assert_eq!(back, r);
        let (s, k) = back.latest_task("c").unwrap();
        assert_eq!((s.array_job.as_str(), k), ("12", 0));
        let (s, k) = back.latest_task("b").unwrap();
        assert_eq!((s.array_job.as_str(), k), ("10", 1));
        assert!(back.latest_task("z").is_none());
        assert!(matches!(
            StudyRecord::open(d.path(), "paper"),
            Err(RecordError::Preset { .. })
        ));
    }
}
