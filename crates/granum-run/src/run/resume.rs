//! The checkpoint of a run: what it holds, writing it with rotation, and
//! reading it back (the newest good one, or a saved state for another run).

use std::fs;
use std::path::Path;
use std::time::Instant;

use granum_io::container::{self, Decoder, Encoder};
use granum_io::scenario::Scenario;

use super::error::{io_err, RunError};
use super::sampler::ShearSampler;
use super::spec::cell_spec;
use super::summary::StageRecord;
use crate::cell::{CellRun, CellSpec};
use crate::checkpoint::{decode_cell_state, encode_cell_state, StateError};
use crate::engine::Ranks;
use crate::rundir::RunDir;

/// Container kind and version of checkpoints.
pub const CHECKPOINT_KIND: &str = "checkpoint";
/// Layout version of the checkpoint payload.
pub const CHECKPOINT_VERSION: u32 = 1;

pub(super) struct Bookkeeping {
    pub(super) timeseries_len: u64,
    pub(super) wall_seconds: f64,
    pub(super) particle_steps: f64,
    pub(super) stages: Vec<StageRecord>,
    pub(super) resumed: u32,
}

fn payload(
    run: &CellRun,
    book: &Bookkeeping,
    resolved: &str,
    sampler: &dyn ShearSampler,
) -> Vec<u8> {
    let mut e = Encoder::new();
    e.put_str(resolved);
    encode_cell_state(&mut e, &run.state());
    e.put_u64(book.timeseries_len);
    e.put_f64(book.wall_seconds);
    e.put_f64(book.particle_steps);
    e.put_u32(book.resumed);
    let stages = serde_json::to_string(&book.stages).unwrap_or_else(|_| "[]".into());
    e.put_str(&stages);
    sampler.save(&mut e);
    e.into_bytes()
}

/// Fault injection for the interruption tests: when the environment variable
/// `GRANUM_FAULT_ABORT_IN_CHECKPOINT` is `k`, the process aborts half-way
/// through writing its k-th checkpoint (counted from 1 within one process),
/// as a power cut or `kill -9` during the write would.
fn abort_in_checkpoint_at() -> Option<u64> {
    std::env::var("GRANUM_FAULT_ABORT_IN_CHECKPOINT")
        .ok()
        .and_then(|v| v.parse().ok())
}

static CHECKPOINTS_WRITTEN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

pub(super) fn write_checkpoint(
    path: &Path,
    run: &CellRun,
    book: &Bookkeeping,
    resolved: &str,
    sampler: &dyn ShearSampler,
) -> Result<(), RunError> {
    let bytes = payload(run, book, resolved, sampler);
    let n = CHECKPOINTS_WRITTEN.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
    if abort_in_checkpoint_at() == Some(n) {
        let mut chunks = 0;
        container::write_atomic_with(path, CHECKPOINT_KIND, CHECKPOINT_VERSION, &bytes, |w, b| {
            chunks += 1;
            if chunks == 2 {
                w.write_all(&b[..b.len() / 2])?;
                w.flush()?;
                std::process::abort();
            }
            w.write_all(b)
        })?;
    } else {
        container::write_atomic(path, CHECKPOINT_KIND, CHECKPOINT_VERSION, &bytes)?;
    }
    Ok(())
}

/// Writes `dir`'s checkpoint by rotation, where `writes` (rank 0 of
/// several; the others only keep the wall time).
#[allow(clippy::too_many_arguments)]
pub(super) fn write_checkpoint_rotating(
    writes: bool,
    dir: &Path,
    run: &CellRun,
    book: &mut Bookkeeping,
    resolved: &str,
    sampler: &dyn ShearSampler,
    wall_before: f64,
    t_start: Instant,
) -> Result<(), RunError> {
    book.wall_seconds = wall_before + t_start.elapsed().as_secs_f64();
    // on several ranks only rank 0 writes
    if !writes {
        return Ok(());
    }
    // new file first (atomic), then rotate: at every instant at least one
    // complete checkpoint exists under one of the three names
    let rd = RunDir::new(dir);
    let (cur, new, prev) = (rd.checkpoint(), rd.checkpoint_new(), rd.checkpoint_prev());
    write_checkpoint(&new, run, book, resolved, sampler)?;
    if cur.exists() {
        fs::rename(&cur, &prev).map_err(io_err(&prev))?;
    }
    fs::rename(&new, &cur).map_err(io_err(&cur))?;
    Ok(())
}

/// True when `dir` holds a checkpoint to resume from.
pub fn has_checkpoint(dir: &Path) -> bool {
    CHECKPOINT_FILES.iter().any(|f| dir.join(f).exists())
}

/// Checkpoint files, newest first.
const CHECKPOINT_FILES: [&str; 3] = [
    crate::rundir::CHECKPOINT,
    crate::rundir::CHECKPOINT_NEW,
    crate::rundir::CHECKPOINT_PREV,
];

/// Whether two resolved scenario texts describe the same run: the texts agree,
/// or (across versions whose resolved text differs only in comments or
/// layout) both parse to the same values.
pub fn same_scenario(a: &str, b: &str) -> bool {
    a == b
        || matches!(
            (
                Scenario::from_toml_str(a, "scenario.toml"),
                Scenario::from_toml_str(b, "checkpoint"),
            ),
            (Ok(x), Ok(y)) if x == y
        )
}

/// Wraps a decoding error of the checkpoint at `path`.
fn state_error(path: &Path) -> impl Fn(StateError) -> RunError + '_ {
    move |source| RunError::State {
        path: path.to_path_buf(),
        source,
    }
}

/// A run's saved state (a checkpoint or a stage file) restored with its own
/// scenario, as `run` would continue it on `threads` threads (the CG
/// sampler's part of the file is not read).
pub fn read_state(path: &Path, threads: usize) -> Result<(Scenario, CellRun), RunError> {
    let bytes = container::read(path, CHECKPOINT_KIND, &[CHECKPOINT_VERSION])?;
    let st = state_error(path);
    let mut d = Decoder::new(&bytes);
    let saved = d.get_str().map_err(|e| st(e.into()))?;
    let scn = Scenario::from_toml_str(saved, &path.display().to_string())?;
    let state = decode_cell_state(&mut d).map_err(&st)?;
    let run = CellRun::restore(cell_spec(&scn, threads), state)?;
    Ok((scn, run))
}

/// Decodes a checkpoint; with `resolved` given, refuses one that belongs to
/// another scenario.
pub(super) fn decode_checkpoint(
    path: &Path,
    spec: &CellSpec,
    resolved: Option<&str>,
    sampler: &mut dyn ShearSampler,
    ranks: &Ranks,
) -> Result<(CellRun, Bookkeeping), RunError> {
    let bytes = container::read(path, CHECKPOINT_KIND, &[CHECKPOINT_VERSION])?;
    let st = state_error(path);
    let mut d = Decoder::new(&bytes);
    let saved = d.get_str().map_err(|e| st(e.into()))?;
    if resolved.is_some_and(|r| !same_scenario(r, saved)) {
        return Err(RunError::ScenarioMismatch {
            checkpoint: path.to_path_buf(),
            scenario: path.with_file_name("scenario.toml"),
        });
    }
    let state = decode_cell_state(&mut d).map_err(&st)?;
    let timeseries_len = d.get_u64().map_err(|e| st(e.into()))?;
    let wall_seconds = d.get_f64().map_err(|e| st(e.into()))?;
    let particle_steps = d.get_f64().map_err(|e| st(e.into()))?;
    let resumed = d.get_u32().map_err(|e| st(e.into()))?;
    let stages_json = d.get_str().map_err(|e| st(e.into()))?;
    let stages: Vec<StageRecord> = serde_json::from_str(stages_json)
        .map_err(|e| st(StateError::Invalid(format!("stage log: {e}"))))?;
    sampler.load(&mut d).map_err(|e| st(e.into()))?;
    d.finish().map_err(|e| st(e.into()))?;
    let run = CellRun::restore_on(spec.clone(), state, ranks.clone())?;
    Ok((
        run,
        Bookkeeping {
            timeseries_len,
            wall_seconds,
            particle_steps,
            stages,
            resumed: resumed + 1,
        },
    ))
}

/// Loads the newest good checkpoint (checkpoint.bin, else one left by an
/// interrupted rotation, else checkpoint.prev.bin), saying on stderr when it
/// falls back past a damaged one.
pub(super) fn load_checkpoint(
    dir: &Path,
    spec: &CellSpec,
    resolved: &str,
    sampler: &mut dyn ShearSampler,
    ranks: &Ranks,
) -> Result<(CellRun, Bookkeeping, Option<String>), RunError> {
    let mut last_err = None;
    for f in CHECKPOINT_FILES {
        let p = dir.join(f);
        if !p.exists() {
            continue;
        }
        match decode_checkpoint(&p, spec, Some(resolved), sampler, ranks) {
            Ok((run, book)) => {
                let warning = last_err.as_ref().map(|e| {
                    format!(
                        "warning: {e}\nwarning: resuming from the previous good checkpoint {}",
                        p.display()
                    )
                });
                return Ok((run, book, warning));
            }
            Err(e @ RunError::ScenarioMismatch { .. }) => return Err(e),
            Err(e) => last_err = Some(e),
        }
    }
    Err(last_err.unwrap_or_else(|| RunError::NoCheckpoint {
        dir: dir.to_path_buf(),
    }))
}
