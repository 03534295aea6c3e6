//! `granum.load`: the products of a finished run directory.

use crate::fields::{json_to_py, Fields, RunInfo};
use granum_run::rundir::RunDir;
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

fn read_json(py: Python<'_>, p: &Path) -> PyResult<Option<Py<PyAny>>> {
    match std::fs::read_to_string(p) {
        Ok(text) => Ok(Some(json_to_py(py, &text).map_err(|e| {
            PyValueError::new_err(format!("{}: {}", p.display(), e.value(py)))
        })?)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(PyValueError::new_err(format!("{}: {e}", p.display()))),
    }
}

/// Reads `dir`'s fields.npz, scenario.toml, metrics.json and run.json.
pub fn load_dir(py: Python<'_>, dir: &Path) -> PyResult<Fields> {
    let npz_path = RunDir::new(dir).fields_npz();
    if !npz_path.is_file() {
        let why = if !dir.is_dir() {
            "no such directory".to_string()
        } else if granum_run::run::has_checkpoint(dir) {
            "the run has not finished (it has a checkpoint; granum.run(out=...) continues it)"
                .to_string()
        } else {
            "no fields.npz (not a finished run directory)".to_string()
        };
        return Err(PyFileNotFoundError::new_err(format!(
            "{}: {why}",
            dir.display()
        )));
    }
    let npz = py
        .detach(|| granum_io::npz::read_npz(&npz_path))
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", npz_path.display())))?;
    let scenario = {
        let p = RunDir::new(dir).scenario();
        if p.is_file() {
            let s = granum_io::scenario::Scenario::from_file(&p)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            Some(crate::scenario::scenario_to_py(py, &s)?)
        } else {
            None
        }
    };
    let info = RunInfo {
        scenario,
        metrics: read_json(py, &RunDir::new(dir).metrics())?,
        summary: read_json(py, &RunDir::new(dir).run_json())?,
        path: Some(dir.display().to_string()),
    };
    Fields::from_npz(py, npz, info)
}

/// Loads the coarse-grained fields of a finished run directory
/// (``fields.npz``: every field with its ``_se`` companion and the grid
/// axes) with its scenario (``scenario.toml``), metrics (``metrics.json``)
/// and summary (``run.json``). Raises FileNotFoundError, saying why, when
/// the directory holds no finished run.
#[pyfunction]
pub fn load(py: Python<'_>, run_dir: PathBuf) -> PyResult<Fields> {
    load_dir(py, &run_dir)
}
