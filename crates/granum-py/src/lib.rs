//! Python bindings of granum (the module `granum`, built with maturin).
//!
//! Everything is done by the Rust crates; this crate only converts between
//! Python objects and their types:
//!
//! - [`load::load`]: a finished run's fields (`fields.npz`), scenario,
//!   metrics and summary;
//! - [`cg::coarse_grain`] and [`cg::TimeAverage`]: granum-cg on frames given
//!   as NumPy arrays;
//! - [`run::run`] and [`study::study`]: granum-run's cell run and
//!   granum-study's parameter study, off the GIL, with progress and Ctrl-C (see [`runner`]).
//!
//! The Python-facing documentation is in the docstrings, `granum.pyi` and
//! `docs/python.md`.

#![warn(missing_docs)]

pub mod arrays;
pub mod cg;
pub mod fields;
pub mod load;
pub mod run;
pub mod runner;
pub mod scenario;
pub mod study;

use pyo3::prelude::*;

/// The scenario of a built-in preset (smoke, quick or paper) as a dict with
/// every value written out; change it and pass it to :func:`granum.run`.
#[pyfunction]
#[pyo3(name = "preset")]
fn preset_dict(py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
    let p = granum_io::scenario::Preset::from_name(name)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    scenario::scenario_to_py(py, &p.scenario())
}

/// A scenario (a preset name, a TOML file or a dict, as :func:`granum.run`
/// takes it) parsed, validated and resolved into a dict with every value.
#[pyfunction]
#[pyo3(name = "scenario")]
fn scenario_dict(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
    let s = scenario::resolve(scenario)?;
    scenario::scenario_to_py(py, &s)
}

/// Granular micromechanics from Python: exact coarse graining of DEM frames
/// (NumPy arrays in, fields out), granum's split-bottom shear cell and its
/// parameter study, and the products of finished runs. All the work is done
/// by granum's Rust crates.
#[pymodule]
#[pyo3(name = "granum")]
fn granum_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("I_TO_P", cg::I_TO_P)?;
    m.add("CONTACT_TO_P", cg::CONTACT_TO_P)?;
    m.add(
        "FIELD_NAMES",
        granum_cg::fields::field_names()
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>(),
    )?;
    m.add_class::<fields::Fields>()?;
    m.add_class::<cg::TimeAverage>()?;
    m.add_function(wrap_pyfunction!(load::load, m)?)?;
    m.add_function(wrap_pyfunction!(cg::coarse_grain, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add_function(wrap_pyfunction!(preset_dict, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_dict, m)?)?;
    Ok(())
}
