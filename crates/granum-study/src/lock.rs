//! One process at a time on a study directory or on a point: an exclusive lock
//! on a small file in the directory, taken with the operating system's file
//! locks ([`std::fs::File::try_lock`]).
//!
//! The OS releases the lock when its process ends, however it ends (a `kill -9`
//! included), so a lock can never outlive its owner: a lock file left behind
//! by a killed process is simply taken over. The file's text names the owner
//! (process id, host, SLURM job), for messages and `granum study --status`;
//! whether the lock is held is decided by the OS lock alone.
//!
//! Taking a lock: open (or create) the file, try the exclusive lock, then make
//! sure the path still names the locked file (an owner removes the file when it
//! releases the lock, and a process that opened it just before holds a lock on
//! a removed file). Asking whether a lock is held ([`holder`]) tries a shared
//! lock for an instant; taking a lock retries for [`BUSY_GRACE`] so that such
//! a look does not make it fail.
//!
//! On a shared file system the lock is only as good as the file system's
//! locks: NFS passes them to the server, so they hold across hosts; a Lustre
//! mount with `localflock` keeps them to one node.

use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{self, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Lock file of a study directory, held by `granum study` while it runs.
pub const STUDY_LOCK: &str = ".granum-study.lock";
/// Lock file of a point directory, held while the point is run.
pub use granum_run::rundir::LOCK as POINT_LOCK;

/// How long [`DirLock::take`] keeps trying a lock that is held before it gives up.
pub const BUSY_GRACE: Duration = Duration::from_millis(500);

/// Who holds (or held) a lock, as its lock file says.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LockOwner {
    /// Process id (empty when the file does not say).
    pub pid: String,
    /// Host name (empty when the file does not say).
    pub host: String,
    /// SLURM job id, when the owner ran as a SLURM job.
    pub slurm_job: Option<String>,
}

impl LockOwner {
    /// This process.
    pub fn this_process() -> Self {
        Self {
            pid: std::process::id().to_string(),
            host: host_name(),
            slurm_job: std::env::var("SLURM_JOB_ID").ok(),
        }
    }

    /// Parses a lock file's text: the pid, the host, then `slurm=JOB` (each line optional).
    pub fn parse(text: &str) -> Self {
        let mut lines = text.lines().map(str::trim);
        let pid = lines.next().unwrap_or("").to_string();
        let host = lines.next().unwrap_or("").to_string();
        let slurm_job = lines
            .next()
            .and_then(|l| l.strip_prefix("slurm="))
            .map(str::to_string);
        Self {
            pid,
            host,
            slurm_job,
        }
    }

    /// The lock file's text.
    pub fn to_text(&self) -> String {
        let mut s = format!("{}\n{}\n", self.pid, self.host);
        if let Some(j) = &self.slurm_job {
            s.push_str(&format!("slurm={j}\n"));
        }
        s
    }

    /// `process 123 on host h (SLURM job 7)`, leaving out what is not known.
    pub fn describe(&self) -> String {
        let mut s = if self.pid.is_empty() {
            "process unknown".to_string()
        } else {
            format!("process {}", self.pid)
        };
        if !self.host.is_empty() {
            s.push_str(&format!(" on host {}", self.host));
        }
        if let Some(j) = &self.slurm_job {
            s.push_str(&format!(" (SLURM job {j})"));
        }
        s
    }
}

/// Why a lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live process holds it.
    #[error(
        "{dir} is in use by another {what} ({}, lock file {path}); wait for it to finish",
        owner.describe()
    )]
    Busy {
        /// The locked directory.
        dir: PathBuf,
        /// What holds such a lock (`granum study`, `granum run-point`).
        what: &'static str,
        /// The holder, as its lock file says.
        owner: LockOwner,
        /// The lock file.
        path: PathBuf,
    },
    /// The lock file could not be opened, locked or written (on a file system
    /// without file locks, too).
    #[error("{path}: cannot take the lock: {source}")]
    Io {
        /// The lock file.
        path: PathBuf,
        /// Cause.
        source: io::Error,
    },
}

/// An exclusive lock on a directory, held until dropped (or until the process ends).
/// Dropping it removes the lock file.
#[derive(Debug)]
pub struct DirLock {
    /// Held open: closing it releases the lock.
    _file: File,
    path: PathBuf,
    replaced: Option<LockOwner>,
}

impl DirLock {
    /// Takes the lock `name` of `dir` for `what` (shown to whoever finds it held).
    pub fn take(dir: &Path, name: &str, what: &'static str) -> Result<Self, LockError> {
        let path = dir.join(name);
        let io_err = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        let give_up = Instant::now() + BUSY_GRACE;
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io_err)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) if Instant::now() < give_up => {
                    std::thread::sleep(Duration::from_millis(20));
                    continue;
                }
                Err(TryLockError::WouldBlock) => {
                    return Err(LockError::Busy {
                        dir: dir.to_path_buf(),
                        what,
                        owner: read_owner(&mut file),
                        path,
                    });
                }
                Err(TryLockError::Error(e)) => return Err(io_err(e)),
            }
            // the owner before us may have released (and removed) the file
            // between our open and our lock: then lock the new one
            if !names_file(&path, &file) {
                continue;
            }
            let mut text = String::new();
            file.read_to_string(&mut text).map_err(io_err)?;
            // a released lock takes its file with it: text left over is the
            // lock of a process that ended without releasing it
            let replaced = (!text.trim().is_empty()).then(|| LockOwner::parse(&text));
            file.set_len(0).map_err(io_err)?;
            file.rewind().map_err(io_err)?;
            file.write_all(LockOwner::this_process().to_text().as_bytes())
                .map_err(io_err)?;
            file.flush().map_err(io_err)?;
            return Ok(Self {
                _file: file,
                path,
                replaced,
            });
        }
    }

    /// The study lock of `dir` ([`STUDY_LOCK`]).
    pub fn study(dir: &Path) -> Result<Self, LockError> {
        Self::take(dir, STUDY_LOCK, "granum study")
    }

    /// The point lock of `dir` ([`POINT_LOCK`]).
    pub fn point(dir: &Path) -> Result<Self, LockError> {
        Self::take(dir, POINT_LOCK, "granum run-point")
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The owner named by a lock file that its process left behind when it
    /// ended without releasing the lock (killed, say), now taken over.
    pub fn replaced(&self) -> Option<&LockOwner> {
        self.replaced.as_ref()
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // removed while still locked; closing the file then releases the lock
        let _ = fs::remove_file(&self.path);
    }
}

/// The owner of the lock file `path` when a live process holds its lock; None when
/// the file does not exist or nobody holds it.
pub fn holder(path: &Path) -> Option<LockOwner> {
    let mut file = File::open(path).ok()?;
    match file.try_lock_shared() {
        Ok(()) => None,
        Err(TryLockError::WouldBlock) => Some(read_owner(&mut file)),
        Err(TryLockError::Error(_)) => None,
    }
}

fn read_owner(file: &mut File) -> LockOwner {
    let mut text = String::new();
    let _ = file.rewind().and_then(|_| file.read_to_string(&mut text));
    LockOwner::parse(&text)
}

/// Whether `path` still names the open `file`.
#[cfg(unix)]
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether `path` still names the open `file` (without inode numbers: whether it exists).
#[cfg(not(unix))]
fn names_file(path: &Path, _file: &File) -> bool {
    path.exists()
}

/// This machine's host name (`/proc/sys/kernel/hostname`, else `HOSTNAME`).
pub fn host_name() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_until_dropped_then_free_and_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let lock = DirLock::point(tmp.path()).unwrap();
        let path = tmp.path().join(POINT_LOCK);
        assert_eq!(lock.path(), path);
        assert!(lock.replaced().is_none());
        let owner = holder(&path).expect("held");
        assert_eq!(owner.pid, std::process::id().to_string());
        assert_eq!(owner.host, host_name());
        // a second taker (another open file, as another process would have) is refused
        match DirLock::point(tmp.path()) {
            Err(LockError::Busy { what, owner, .. }) => {
                assert_eq!(what, "granum run-point");
                assert_eq!(owner.pid, std::process::id().to_string());
            }
            other => panic!("expected Busy, got {other:?}"),
        }
        drop(lock);
        assert!(holder(&path).is_none());
        assert!(!path.exists(), "the lock file goes with the lock");
    }

    #[test]
    fn a_file_left_behind_is_taken_over_and_named() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join(STUDY_LOCK);
        // what a killed owner leaves: the text, no OS lock
        fs::write(&path, "4242\nanother-host.invalid\nslurm=77\n").unwrap();
        assert!(holder(&path).is_none(), "a file alone is no lock");
        let lock = DirLock::study(tmp.path()).unwrap();
        let old = lock.replaced().expect("the old owner is named");
        assert_eq!(old.pid, "4242");
        assert_eq!(old.host, "another-host.invalid");
        assert_eq!(old.slurm_job.as_deref(), Some("77"));
        let now = LockOwner::parse(&fs::read_to_string(&path).unwrap());
        assert_eq!(now.pid, std::process::id().to_string());
    }

    #[test]
    fn owner_text_round_trips() {
        let o = LockOwner {
            pid: "12".into(),
            host: "h".into(),
            slurm_job: Some("9".into()),
        };
        assert_eq!(LockOwner::parse(&o.to_text()), o);
        assert_eq!(o.describe(), "process 12 on host h (SLURM job 9)");
        assert_eq!(LockOwner::parse("5\n").describe(), "process 5");
    }
}
