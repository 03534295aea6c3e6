//! NumPy arrays in and out: every input goes through `numpy.asarray` with the
//! wanted dtype, its shape is checked against what the caller expects, and a
//! wrong shape or a non-finite value is a `ValueError` that names the argument.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// One expected dimension of an input array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// Any length; the first such dimension's length is returned as N.
    Any,
    /// Exactly this length.
    Is(usize),
}

fn shape_text(dims: &[Dim], n_name: &str) -> String {
    let parts: Vec<String> = dims
        .iter()
        .map(|d| match d {
            Dim::Any => n_name.to_string(),
            Dim::Is(k) => k.to_string(),
        })
        .collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

fn got_text(shape: &[usize]) -> String {
    match shape.len() {
        0 => "a scalar".to_string(),
        1 => format!("shape ({},)", shape[0]),
        _ => format!(
            "shape ({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn asarray<'py>(obj: &Bound<'py, PyAny>, dtype: &str, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    np.call_method1("asarray", (obj, np.getattr(dtype)?))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "{name}: cannot be read as an array of {dtype} ({e})"
            ))
        })
}

fn check_shape(shape: &[usize], dims: &[Dim], name: &str, n_name: &str) -> PyResult<()> {
    let ok = shape.len() == dims.len()
        && shape.iter().zip(dims).all(|(&s, d)| match d {
            Dim::Any => true,
            Dim::Is(k) => s == *k,
        });
    if ok {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: expected an array of shape {}, got {}",
            shape_text(dims, n_name),
            got_text(shape)
        )))
    }
}

/// A float64 input: its shape (checked against `dims`) and its values in C order.
/// `n_name` names the free dimension in messages ("N", "M").
pub fn f64_array(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dims: &[Dim],
    n_name: &str,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let a = asarray(obj, "float64", name)?;
    let arr = a.cast_into::<PyArrayDyn<f64>>().map_err(|_| {
        PyTypeError::new_err(format!("{name}: cannot be read as an array of float64"))
    })?;
    let shape = arr.shape().to_vec();
    check_shape(&shape, dims, name, n_name)?;
    let ro = arr.readonly();
    let values: Vec<f64> = ro.as_array().iter().copied().collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: value {} at flat index {i} is not finite",
            values[i]
        )));
    }
    Ok((shape, values))
}

/// An (N, 3) float64 input as rows.
pub fn rows3(obj: &Bound<'_, PyAny>, name: &str, n_name: &str) -> PyResult<Vec<[f64; 3]>> {
    let (_, v) = f64_array(obj, name, &[Dim::Any, Dim::Is(3)], n_name)?;
    Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// An (N,) float64 input.
pub fn vec1(obj: &Bound<'_, PyAny>, name: &str, n_name: &str) -> PyResult<Vec<f64>> {
    Ok(f64_array(obj, name, &[Dim::Any], n_name)?.1)
}

/// An (N,) integer input (booleans count as 0 and 1); floats are refused
/// rather than truncated.
pub fn int_vec(obj: &Bound<'_, PyAny>, name: &str, n_name: &str) -> PyResult<Vec<i64>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let raw = np.call_method1("asarray", (obj,))?;
    let kind: String = raw.getattr("dtype")?.getattr("kind")?.extract()?;
    let len: usize = raw.getattr("size")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "b") && len > 0 {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected integers, got an array of dtype {}",
            raw.getattr("dtype")?.str()?
        )));
    }
    let a = asarray(obj, "int64", name)?;
    let arr = a.cast_into::<PyArrayDyn<i64>>().map_err(|_| {
        PyTypeError::new_err(format!("{name}: cannot be read as an array of int64"))
    })?;
    let shape = arr.shape().to_vec();
    check_shape(&shape, &[Dim::Any], name, n_name)?;
    let ro = arr.readonly();
    Ok(ro.as_array().iter().copied().collect())
}

/// A new NumPy array of the given C-order shape owning `data`.
pub fn to_numpy<'py>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("array of shape {shape:?}: {e}")))?;
    let arr = a.into_pyarray(py);
    // results are read-only so that a shared array is not changed by accident
    arr.getattr("flags")?.setattr("writeable", false)?;
    Ok(arr.into_any())
}

/// A sequence of `len` floats (a tuple, list or array), by name.
pub fn floats(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let (_, v) = f64_array(obj, name, &[Dim::Is(len)], "N")?;
    Ok(v)
}

/// A tuple of ints from a shape.
pub fn shape_tuple<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, shape.iter().copied())
}
