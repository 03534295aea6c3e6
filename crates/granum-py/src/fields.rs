//! `granum.Fields`: coarse-grained fields as NumPy arrays, by name.

use crate::arrays::{shape_tuple, to_numpy};
use pyo3::exceptions::{PyAttributeError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::collections::HashMap;
use std::sync::OnceLock;

/// Coarse-grained fields on a grid, as read-only NumPy arrays.
///
/// A mapping from names to arrays: every field (``"density"``,
/// ``"velocity"``, ``"stress"``, ...) and its block standard error
/// (``"density_se"``, ...). A field's array has the grid's shape followed by
/// its components: ``(nx, nz)`` for a scalar on the study's x-z grid,
/// ``(nx, nz, 3)`` for a vector, ``(nx, nz, 3, 3)`` for a tensor (row-major,
/// first index force, second branch for the contact stress). Index ``[ix, iz]``
/// is the grid point ``(x[ix], z[iz])``.
///
/// Fields from one frame have no standard error: their ``_se`` arrays are NaN.
/// Fields read with :func:`granum.load` also carry the run's scenario, metrics
/// and summary; for fields computed in memory those are ``None``.
#[pyclass(module = "granum", frozen)]
pub struct Fields {
    names: Vec<String>,
    arrays: Vec<(String, Py<PyAny>)>,
    units: Vec<(String, String)>,
    axes: Vec<(String, Py<PyAny>)>,
    grid_shape: Vec<usize>,
    meta: Py<PyAny>,
    scenario: Option<Py<PyAny>>,
    metrics: Option<Py<PyAny>>,
    summary: Option<Py<PyAny>>,
    path: Option<String>,
}

/// What a loaded run adds to its fields.
#[derive(Default)]
pub struct RunInfo {
    /// The scenario as a dict.
    pub scenario: Option<Py<PyAny>>,
    /// metrics.json as a dict.
    pub metrics: Option<Py<PyAny>>,
    /// run.json as a dict.
    pub summary: Option<Py<PyAny>>,
    /// The run directory.
    pub path: Option<String>,
}

/// Units of the fields by name (from granum-cg's field table).
pub fn units() -> &'static HashMap<String, String> {
    static UNITS: OnceLock<HashMap<String, String>> = OnceLock::new();
    UNITS.get_or_init(|| {
        // the table is only exposed through computed fields: those of an
        // empty one-point frame
        let mut m = HashMap::new();
        let dom = granum_cg::Domain {
            lo: [0.0; 3],
            hi: [1.0; 3],
        };
        let built = granum_cg::Grid::new(&granum_cg::O, dom, [1, 1, 1])
            .ok()
            .and_then(|g| {
                let cg = granum_cg::CoarseGrainer::new(granum_cg::Gaussian::new(1.0).ok()?, g);
                let mut avg = granum_cg::TimeAverager::new(&cg, 0.0, 0.0, 1).ok()?;
                let snap = granum_cg::Snapshot {
                    time: 0.0,
                    particles: &[],
                    contacts: &[],
                };
                avg.add_snapshot(&cg, &snap).ok()?;
                avg.fields().ok()
            });
        if let Some(f) = built {
            for field in &f.fields {
                m.insert(field.name.to_string(), field.unit.to_string());
            }
        }
        m
    })
}

impl Fields {
    /// From granum-cg's fields.
    pub fn from_cg(py: Python<'_>, f: &granum_cg::Fields, info: RunInfo) -> PyResult<Self> {
        let meta_json = granum_run::fields_out::meta_json(&f.meta, &[]);
        let meta = json_to_py(py, &meta_json)?;
        let mut arrays = Vec::new();
        let mut axes = Vec::new();
        for a in &f.axes {
            let arr = to_numpy(py, &[a.values.len()], a.values.clone())?.unbind();
            axes.push((a.name.to_string(), arr));
        }
        let gs = f.grid_shape();
        let mut names = Vec::new();
        let mut units = Vec::new();
        for field in &f.fields {
            let mut shape = gs.clone();
            shape.extend_from_slice(&field.component_shape);
            let v = to_numpy(py, &shape, field.values.clone())?.unbind();
            let se = to_numpy(py, &shape, field.std_error.clone())?.unbind();
            names.push(field.name.to_string());
            units.push((field.name.to_string(), field.unit.to_string()));
            arrays.push((field.name.to_string(), v));
            arrays.push((format!("{}_se", field.name), se));
        }
        Ok(Self {
            names,
            arrays,
            units,
            axes,
            grid_shape: gs,
            meta,
            scenario: info.scenario,
            metrics: info.metrics,
            summary: info.summary,
            path: info.path,
        })
    }

    /// From the arrays of a `fields.npz` (axes `x`, `y`, `z` and fields with
    /// their `_se` companions) and its metadata JSON.
    pub fn from_npz(py: Python<'_>, npz: granum_io::npz::NpzFile, info: RunInfo) -> PyResult<Self> {
        let meta = match &npz.metadata {
            Some(m) => json_to_py(py, m)?,
            None => PyDict::new(py).into_any().unbind(),
        };
        let table = units();
        let mut axes = Vec::new();
        let mut arrays = Vec::new();
        let mut names = Vec::new();
        let mut units = Vec::new();
        for a in npz.arrays {
            let is_axis = matches!(a.name.as_str(), "x" | "y" | "z") && a.shape.len() == 1;
            let arr = to_numpy(py, &a.shape, a.data)?.unbind();
            if is_axis {
                axes.push((a.name, arr));
                continue;
            }
            if !a.name.ends_with("_se") {
                names.push(a.name.clone());
                units.push((
                    a.name.clone(),
                    table.get(&a.name).cloned().unwrap_or_default(),
                ));
            }
            arrays.push((a.name, arr));
        }
        let grid_shape: Vec<usize> = axes
            .iter()
            .map(|(_, a)| a.bind(py).len().unwrap_or(0))
            .collect();
        Ok(Self {
            names,
            arrays,
            units,
            axes,
            grid_shape,
            meta,
            scenario: info.scenario,
            metrics: info.metrics,
            summary: info.summary,
            path: info.path,
        })
    }

    fn find(&self, name: &str) -> Option<&Py<PyAny>> {
        self.arrays.iter().find(|(n, _)| n == name).map(|(_, a)| a)
    }

    fn axis(&self, py: Python<'_>, name: &str) -> Option<Py<PyAny>> {
        self.axes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, a)| a.clone_ref(py))
    }
}

/// Parses JSON text into Python objects with the standard library.
pub fn json_to_py(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

#[pymethods]
impl Fields {
    /// The array called ``name`` (a field or a ``<field>_se`` standard error).
    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        match self.find(name) {
            Some(a) => Ok(a.clone_ref(py)),
            None => Err(PyKeyError::new_err(format!(
                "no field {name:?}; the fields are: {}",
                self.names.join(", ")
            ))),
        }
    }

    /// The array called ``name``, or ``default`` when there is none.
    #[pyo3(signature = (name, default=None))]
    fn get(&self, py: Python<'_>, name: &str, default: Option<Py<PyAny>>) -> Option<Py<PyAny>> {
        self.find(name).map(|a| a.clone_ref(py)).or(default)
    }

    fn __contains__(&self, name: &str) -> bool {
        self.find(name).is_some()
    }

    fn __len__(&self) -> usize {
        self.arrays.len()
    }

    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let keys = PyList::new(py, self.arrays.iter().map(|(n, _)| n.as_str()))?;
        Ok(keys.try_iter()?.into_any().unbind())
    }

    /// Every array name: each field followed by its ``_se`` companion.
    fn keys(&self) -> Vec<String> {
        self.arrays.iter().map(|(n, _)| n.clone()).collect()
    }

    /// ``(name, array)`` pairs, in the order of :meth:`keys`.
    fn items(&self, py: Python<'_>) -> Vec<(String, Py<PyAny>)> {
        self.arrays
            .iter()
            .map(|(n, a)| (n.clone(), a.clone_ref(py)))
            .collect()
    }

    /// Every array and axis in a plain dict (as ``numpy.savez`` takes it).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, a) in self.axes.iter().chain(&self.arrays) {
            d.set_item(n, a.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Field names (without the ``_se`` companions), in output order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Unit of each field in the simulation's units (d, m, g), by name.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, u) in &self.units {
            d.set_item(n, u)?;
        }
        Ok(d)
    }

    /// The grid axes (cell midpoints) by name, resolved axes only.
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, a) in &self.axes {
            d.set_item(n, a.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Grid midpoints along x (``None`` when x is averaged over).
    #[getter]
    fn x(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.axis(py, "x")
    }

    /// Grid midpoints along y (``None`` when y is averaged over).
    #[getter]
    fn y(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.axis(py, "y")
    }

    /// Grid midpoints along z (``None`` when z is averaged over).
    #[getter]
    fn z(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.axis(py, "z")
    }

    /// Shape of a scalar field: the point counts of the resolved axes.
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        shape_tuple(py, &self.grid_shape)
    }

    /// Coarse-graining metadata: kernel, width, cutoff, coordinates, window,
    /// samples per block, the divisor of the averaged directions, the domain.
    #[getter]
    fn meta(&self, py: Python<'_>) -> Py<PyAny> {
        self.meta.clone_ref(py)
    }

    /// The run's resolved scenario (``scenario.toml``) as a dict, for fields
    /// read with :func:`granum.load`; else ``None``.
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.scenario.as_ref().map(|s| s.clone_ref(py))
    }

    /// The run's ``metrics.json`` as a dict (shear-band width, skew stress,
    /// steady-state decision, ...), for fields read with :func:`granum.load`.
    #[getter]
    fn metrics(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.metrics.as_ref().map(|s| s.clone_ref(py))
    }

    /// The run's ``run.json`` as a dict (particle counts, bed height, wall
    /// time, state digest), for fields read with :func:`granum.load`.
    #[getter]
    fn summary(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.summary.as_ref().map(|s| s.clone_ref(py))
    }

    /// The run directory, for fields read with :func:`granum.load`.
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.clone()
    }

    fn __getattr__(&self, name: &str) -> PyResult<Py<PyAny>> {
        Err(PyAttributeError::new_err(format!(
            "'Fields' object has no attribute {name:?} (fields are read by name: fields[{name:?}])"
        )))
    }

    fn __repr__(&self) -> String {
        let axes: Vec<String> = self
            .axes
            .iter()
            .zip(&self.grid_shape)
            .map(|((n, _), k)| format!("{n}: {k}"))
            .collect();
        let from = self
            .path
            .as_ref()
            .map(|p| format!(", path={p:?}"))
            .unwrap_or_default();
        format!(
            "<granum.Fields {} fields on grid {{{}}}{from}>",
            self.names.len(),
            axes.join(", ")
        )
    }
}
