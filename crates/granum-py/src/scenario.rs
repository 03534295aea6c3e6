//! Scenarios from Python: a preset name, a TOML file, or a dict (optionally
//! naming a preset whose values it overrides), always validated by
//! granum-io's parser so that errors carry its diagnostics.

use granum_io::scenario::{Preset, Scenario};
use pyo3::exceptions::{PyFileNotFoundError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

/// The key of a scenario dict that names the preset it starts from.
pub const PRESET_KEY: &str = "preset";

fn scenario_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A Python value as a TOML value (`what` names it in errors).
pub fn py_to_toml(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        let v: i64 = obj.extract().map_err(|_| {
            PyValueError::new_err(format!("{what}: {obj} does not fit a 64-bit integer"))
        })?;
        return Ok(toml::Value::Integer(v));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{what}: key {k} is not a string")))?;
            let val = py_to_toml(&v, &format!("{what}.{key}"))?;
            t.insert(key, val);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(py_to_toml(&v?, &format!("{what}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    if obj.is_none() {
        return Err(PyValueError::new_err(format!(
            "{what}: None has no TOML form; leave the key out to take its default"
        )));
    }
    // NumPy scalars and the like: by their float or int value
    if let Ok(v) = obj.extract::<i64>() {
        if obj.hasattr("dtype")?
            && obj.getattr("dtype")?.getattr("kind")?.extract::<String>()? != "f"
        {
            return Ok(toml::Value::Integer(v));
        }
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(v));
    }
    Err(PyTypeError::new_err(format!(
        "{what}: a {} has no TOML form (use bool, int, float, str, list or dict)",
        obj.get_type().name()?
    )))
}

/// A TOML value as a Python value.
pub fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        toml::Value::Array(a) => {
            let items: Vec<Py<PyAny>> = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<_>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A scenario as a Python dict (every value resolved).
pub fn scenario_to_py(py: Python<'_>, s: &Scenario) -> PyResult<Py<PyAny>> {
    let text = s.resolved_toml();
    let t: toml::Table = toml::from_str(&text)
        .map_err(|e| PyValueError::new_err(format!("resolved scenario: {e}")))?;
    toml_to_py(py, &toml::Value::Table(t))
}

fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

fn preset(name: &str) -> PyResult<Preset> {
    Preset::from_name(name).map_err(scenario_err)
}

/// A scenario from a dict: the values of `preset` (if the dict names one)
/// overridden by the dict's, parsed and validated as a TOML file would be.
pub fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Scenario> {
    let mut over = match py_to_toml(d.as_any(), "scenario")? {
        toml::Value::Table(t) => t,
        _ => unreachable!("a dict converts to a table"),
    };
    let mut table = match over.remove(PRESET_KEY) {
        Some(toml::Value::String(p)) => {
            let text = preset(&p)?.scenario().resolved_toml();
            toml::from_str::<toml::Table>(&text)
                .map_err(|e| PyValueError::new_err(format!("preset {p}: {e}")))?
        }
        Some(other) => {
            let msg = format!(
                "scenario[{PRESET_KEY:?}]: expected a preset name (smoke, quick or paper), \
                 got {other}"
            );
            return Err(PyValueError::new_err(msg));
        }
        None => toml::Table::new(),
    };
    merge(&mut table, over);
    let text = toml::to_string(&table)
        .map_err(|e| PyValueError::new_err(format!("scenario dict as TOML: {e}")))?;
    Scenario::from_toml_str(&text, "<scenario dict>").map_err(scenario_err)
}

/// A scenario from what `granum.run` accepts: a dict, a preset name or a path.
pub fn resolve(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(d) = obj.cast::<PyDict>() {
        return from_dict(d);
    }
    if let Ok(s) = obj.extract::<String>() {
        if let Ok(p) = Preset::from_name(&s) {
            return Ok(p.scenario());
        }
        return from_file(Path::new(&s), true);
    }
    if let Ok(p) = obj.extract::<PathBuf>() {
        return from_file(&p, false);
    }
    Err(PyTypeError::new_err(format!(
        "scenario: expected a preset name (smoke, quick, paper), a path to a TOML file or a \
         dict, got a {}",
        obj.get_type().name()?
    )))
}

fn from_file(p: &Path, maybe_preset: bool) -> PyResult<Scenario> {
    if !p.is_file() {
        let hint = if maybe_preset {
            " and not a preset name (smoke, quick, paper)"
        } else {
            ""
        };
        return Err(PyFileNotFoundError::new_err(format!(
            "scenario {}: no such file{hint}",
            p.display()
        )));
    }
    Scenario::from_file(p).map_err(scenario_err)
}
