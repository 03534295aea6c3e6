//! `granum.coarse_grain` and `granum.TimeAverage`: granum-cg on frames given
//! as NumPy arrays.

use crate::arrays::{int_vec, rows3, vec1};
use crate::fields::{Fields, RunInfo};
use granum_cg::{
    CgContact, CgParticle, CoarseGrainer, ContactKind, Coordinates, Domain, Gaussian, Grid, Lucy,
    Snapshot, TimeAverager, O, X, XYZ, XZ, Z,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Contact kind code: a contact between two free particles (segment x_I -> x_P).
pub const I_TO_P: i64 = 0;
/// Contact kind code: a free particle P against a fixed particle or a wall
/// (segment c -> x_P; also feeds the boundary densities).
pub const CONTACT_TO_P: i64 = 1;

fn cg_err(e: granum_cg::CgError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Kernel, grid and coordinates of a coarse-graining set-up.
pub fn coarse_grainer(
    bounds: &Bound<'_, PyAny>,
    grid: &Bound<'_, PyAny>,
    coordinates: &str,
    kernel: &str,
    width: f64,
    cutoff: f64,
) -> PyResult<CoarseGrainer> {
    let coords: &dyn Coordinates = match coordinates.to_ascii_uppercase().as_str() {
        "XZ" => &XZ,
        "X" => &X,
        "Z" => &Z,
        "XYZ" => &XYZ,
        "O" => &O,
        other => {
            return Err(PyValueError::new_err(format!(
                "coordinates: {other:?} is not one of \"XZ\", \"X\", \"Z\", \"XYZ\", \"O\""
            )))
        }
    };
    let (shape, b) = crate::arrays::f64_array(
        bounds,
        "box",
        &[crate::arrays::Dim::Is(2), crate::arrays::Dim::Is(3)],
        "N",
    )
    .map_err(|e| {
        PyValueError::new_err(format!(
            "{} (box is ((xlo, ylo, zlo), (xhi, yhi, zhi)))",
            e.value(bounds.py())
        ))
    })?;
    debug_assert_eq!(shape, [2, 3]);
    let domain = Domain {
        lo: [b[0], b[1], b[2]],
        hi: [b[3], b[4], b[5]],
    };
    let resolved = coords.resolved();
    let n_res = resolved.iter().filter(|r| **r).count();
    let counts: Vec<i64> = if grid.is_none() {
        if n_res > 0 {
            return Err(PyValueError::new_err(format!(
                "grid: give the point counts of the {n_res} direction(s) coordinates \
                 {coordinates:?} resolve, e.g. grid=(50, 50)"
            )));
        }
        vec![]
    } else {
        int_vec(grid, "grid", "k")?
    };
    let mut n = [1usize; 3];
    if counts.len() == 3 {
        for k in 0..3 {
            n[k] = usize::try_from(counts[k]).unwrap_or(0);
        }
    } else if counts.len() == n_res {
        let mut it = counts.iter();
        for k in 0..3 {
            if resolved[k] {
                n[k] = usize::try_from(*it.next().unwrap_or(&0)).unwrap_or(0);
            }
        }
    } else {
        return Err(PyValueError::new_err(format!(
            "grid: coordinates {coordinates:?} resolve {n_res} direction(s); give that many \
             point counts (or three, nx, ny, nz), got {}",
            counts.len()
        )));
    }
    for k in 0..3 {
        if resolved[k] && n[k] == 0 {
            return Err(PyValueError::new_err(format!(
                "grid: need at least one point along {}, got {:?}",
                ["x", "y", "z"][k],
                counts
            )));
        }
    }
    let g = Grid::new(coords, domain, n).map_err(cg_err)?;
    match kernel.to_ascii_lowercase().as_str() {
        "gaussian" => Ok(CoarseGrainer::new(
            Gaussian::with_cutoff(width, cutoff * width).map_err(cg_err)?,
            g,
        )),
        "lucy" => Ok(CoarseGrainer::new(Lucy::new(width).map_err(cg_err)?, g)),
        other => Err(PyValueError::new_err(format!(
            "kernel: {other:?} is not \"gaussian\" or \"lucy\""
        ))),
    }
}

/// One frame: free particles and oriented contacts.
pub struct Frame {
    particles: Vec<CgParticle>,
    contacts: Vec<CgContact>,
}

/// The contact arrays of one frame, as given (any may be missing).
pub struct ContactArgs<'a, 'py> {
    /// `contact_p`: index of P among the particles, (M,).
    pub p: Option<&'a Bound<'py, PyAny>>,
    /// `contact_force`: force on P, (M, 3).
    pub force: Option<&'a Bound<'py, PyAny>>,
    /// `contact_branch`: the segment vector, (M, 3).
    pub branch: Option<&'a Bound<'py, PyAny>>,
    /// `contact_point`: the contact point, (M, 3).
    pub point: Option<&'a Bound<'py, PyAny>>,
    /// `contact_kind`: [`I_TO_P`] or [`CONTACT_TO_P`], (M,).
    pub kind: Option<&'a Bound<'py, PyAny>>,
    /// `contact_normal`: unit normal from I to P, (M, 3), optional.
    pub normal: Option<&'a Bound<'py, PyAny>>,
    /// `contact_couple`: rolling + torsion couple on P, (M, 3), optional.
    pub couple: Option<&'a Bound<'py, PyAny>>,
}

fn same_len<T>(v: &[T], m: usize, name: &str) -> PyResult<()> {
    if v.len() == m {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: has {} rows, contact_p has {m} (one row per contact)",
            v.len()
        )))
    }
}

impl Frame {
    /// Reads and checks one frame's arrays.
    pub fn read(
        positions: &Bound<'_, PyAny>,
        velocities: &Bound<'_, PyAny>,
        masses: &Bound<'_, PyAny>,
        torques: Option<&Bound<'_, PyAny>>,
        c: ContactArgs<'_, '_>,
    ) -> PyResult<Frame> {
        let pos = rows3(positions, "positions", "N")?;
        let n = pos.len();
        let vel = rows3(velocities, "velocities", "N")?;
        if vel.len() != n {
            return Err(PyValueError::new_err(format!(
                "velocities: has {} rows, positions has {n} (one row per particle)",
                vel.len()
            )));
        }
        let mass = vec1(masses, "masses", "N")?;
        if mass.len() != n {
            return Err(PyValueError::new_err(format!(
                "masses: has {} values, positions has {n} rows (one per particle)",
                mass.len()
            )));
        }
        if let Some(i) = mass.iter().position(|m| *m <= 0.0) {
            return Err(PyValueError::new_err(format!(
                "masses[{i}] = {} is not positive",
                mass[i]
            )));
        }
        let torque = match torques {
            Some(t) => {
                let t = rows3(t, "torques", "N")?;
                if t.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "torques: has {} rows, positions has {n} (one row per particle)",
                        t.len()
                    )));
                }
                t
            }
            None => vec![[0.0; 3]; n],
        };
        let particles: Vec<CgParticle> = (0..n)
            .map(|i| CgParticle {
                pos: pos[i],
                vel: vel[i],
                mass: mass[i],
                torque: torque[i],
            })
            .collect();
        let contacts = Self::read_contacts(&pos, c)?;
        Ok(Frame {
            particles,
            contacts,
        })
    }

    fn read_contacts(pos: &[[f64; 3]], c: ContactArgs<'_, '_>) -> PyResult<Vec<CgContact>> {
        let given = [
            ("contact_p", c.p.is_some()),
            ("contact_force", c.force.is_some()),
            ("contact_branch", c.branch.is_some()),
            ("contact_point", c.point.is_some()),
            ("contact_kind", c.kind.is_some()),
        ];
        if given.iter().all(|(_, g)| !g) {
            if c.normal.is_some() || c.couple.is_some() {
                return Err(PyValueError::new_err(
                    "contact_normal / contact_couple given without the contacts: give \
                     contact_p, contact_force, contact_branch, contact_point and contact_kind",
                ));
            }
            return Ok(Vec::new());
        }
        let missing: Vec<&str> = given.iter().filter(|(_, g)| !g).map(|(n, _)| *n).collect();
        if !missing.is_empty() {
            return Err(PyValueError::new_err(format!(
                "contacts need contact_p, contact_force, contact_branch, contact_point and \
                 contact_kind; missing: {}",
                missing.join(", ")
            )));
        }
        let (Some(pa), Some(fa), Some(ba), Some(ca), Some(ka)) =
            (c.p, c.force, c.branch, c.point, c.kind)
        else {
            unreachable!("checked above")
        };
        let p = int_vec(pa, "contact_p", "M")?;
        let m = p.len();
        let n = pos.len();
        if let Some(k) = p.iter().position(|&i| i < 0 || i as usize >= n) {
            return Err(PyValueError::new_err(format!(
                "contact_p[{k}] = {} is not a particle index (0 <= p < {n}); P is the free \
                 particle the force acts on",
                p[k]
            )));
        }
        let force = rows3(fa, "contact_force", "M")?;
        same_len(&force, m, "contact_force")?;
        let branch = rows3(ba, "contact_branch", "M")?;
        same_len(&branch, m, "contact_branch")?;
        let point = rows3(ca, "contact_point", "M")?;
        same_len(&point, m, "contact_point")?;
        let kinds = int_vec(ka, "contact_kind", "M")?;
        same_len(&kinds, m, "contact_kind")?;
        let normal = match c.normal {
            Some(a) => {
                let v = rows3(a, "contact_normal", "M")?;
                same_len(&v, m, "contact_normal")?;
                if let Some(k) = v.iter().position(|n| (norm(n) - 1.0).abs() > 1e-6) {
                    return Err(PyValueError::new_err(format!(
                        "contact_normal[{k}] = {:?} is not a unit vector",
                        v[k]
                    )));
                }
                Some(v)
            }
            None => None,
        };
        let couple = match c.couple {
            Some(a) => {
                let v = rows3(a, "contact_couple", "M")?;
                same_len(&v, m, "contact_couple")?;
                v
            }
            None => vec![[0.0; 3]; m],
        };
        let mut out = Vec::with_capacity(m);
        for k in 0..m {
            let kind = match kinds[k] {
                I_TO_P => ContactKind::IToP,
                CONTACT_TO_P => ContactKind::ContactToP,
                other => {
                    return Err(PyValueError::new_err(format!(
                        "contact_kind[{k}] = {other}: expected {I_TO_P} (granum.I_TO_P, two free \
                         particles) or {CONTACT_TO_P} (granum.CONTACT_TO_P, against a fixed \
                         particle or a wall)"
                    )))
                }
            };
            let b = branch[k];
            let nv = match &normal {
                Some(v) => v[k],
                None => {
                    let l = norm(&b);
                    if l == 0.0 {
                        return Err(PyValueError::new_err(format!(
                            "contact_branch[{k}] is zero: give contact_normal for this contact"
                        )));
                    }
                    [b[0] / l, b[1] / l, b[2] / l]
                }
            };
            out.push(CgContact {
                force_on_p: force[k],
                couple_on_p: couple[k],
                x_p: pos[p[k] as usize],
                branch: b,
                contact_point: point[k],
                normal: nv,
                kind,
            });
        }
        Ok(out)
    }

    /// The frame as a granum-cg snapshot at `time`.
    pub fn snapshot(&self, time: f64) -> Snapshot<'_> {
        Snapshot {
            time,
            particles: &self.particles,
            contacts: &self.contacts,
        }
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Coarse-grains one frame of N free particles and M contacts; returns its
/// fields (their ``_se`` standard errors are NaN: one frame has no blocks).
///
/// Particles (free ones only; fixed wall particles enter as contact
/// partners): ``positions``, ``velocities`` (N, 3), ``masses`` (N,) > 0,
/// optional ``torques`` (N, 3), the total contact torque on each particle
/// (used only by the angular-momentum residual).
///
/// Contacts, each physical contact once, with P the free particle the force
/// acts on: ``contact_p`` (M,) int, the index of P; ``contact_force`` (M, 3),
/// the force on P; ``contact_branch`` (M, 3), ``x_P - x_I`` (minimum image)
/// for ``I_TO_P`` or ``x_P - c`` for ``CONTACT_TO_P``; ``contact_point``
/// (M, 3), the contact point c; ``contact_kind`` (M,) int, ``I_TO_P`` (0,
/// two free particles) or ``CONTACT_TO_P`` (1, against a fixed particle or
/// a wall); optional ``contact_normal`` (M, 3), the unit normal from I to P
/// (default: the branch direction); optional ``contact_couple`` (M, 3), the
/// rolling and torsion couple on P.
///
/// Grid: ``box = ((xlo, ylo, zlo), (xhi, yhi, zhi))``; ``coordinates`` is
/// ``"XZ"`` (x and z resolved, averaged over y), ``"X"``, ``"Z"``,
/// ``"XYZ"`` or ``"O"`` (the whole box); ``grid`` gives the point counts of
/// the resolved directions (or all three). Fields are per unit volume.
/// Kernel: ``"gaussian"`` of standard deviation ``width`` cut off at
/// ``cutoff * width``, or ``"lucy"`` of radius ``width``. ``time`` is the
/// frame's time (metadata only).
///
/// Raises ValueError, naming the argument, for wrong shapes, lengths,
/// indices, kinds, non-unit normals and non-finite values.
#[pyfunction]
#[pyo3(signature = (
    positions, velocities, masses, *, r#box, grid=None, coordinates="XZ", kernel="gaussian",
    width=1.0, cutoff=3.0, torques=None, contact_p=None, contact_force=None,
    contact_branch=None, contact_point=None, contact_kind=None, contact_normal=None,
    contact_couple=None, time=0.0
))]
#[allow(clippy::too_many_arguments)]
pub fn coarse_grain(
    py: Python<'_>,
    positions: &Bound<'_, PyAny>,
    velocities: &Bound<'_, PyAny>,
    masses: &Bound<'_, PyAny>,
    r#box: &Bound<'_, PyAny>,
    grid: Option<&Bound<'_, PyAny>>,
    coordinates: &str,
    kernel: &str,
    width: f64,
    cutoff: f64,
    torques: Option<&Bound<'_, PyAny>>,
    contact_p: Option<&Bound<'_, PyAny>>,
    contact_force: Option<&Bound<'_, PyAny>>,
    contact_branch: Option<&Bound<'_, PyAny>>,
    contact_point: Option<&Bound<'_, PyAny>>,
    contact_kind: Option<&Bound<'_, PyAny>>,
    contact_normal: Option<&Bound<'_, PyAny>>,
    contact_couple: Option<&Bound<'_, PyAny>>,
    time: f64,
) -> PyResult<Fields> {
    let none = py.None().into_bound(py);
    let cg = coarse_grainer(
        r#box,
        grid.unwrap_or(&none),
        coordinates,
        kernel,
        width,
        cutoff,
    )?;
    let frame = Frame::read(
        positions,
        velocities,
        masses,
        torques,
        ContactArgs {
            p: contact_p,
            force: contact_force,
            branch: contact_branch,
            point: contact_point,
            kind: contact_kind,
            normal: contact_normal,
            couple: contact_couple,
        },
    )?;
    if !time.is_finite() {
        return Err(PyValueError::new_err(format!(
            "time = {time} is not finite"
        )));
    }
    let fields = py
        .detach(|| -> Result<granum_cg::Fields, granum_cg::CgError> {
            let mut avg = TimeAverager::new(&cg, time, time, 1)?;
            avg.add_snapshot(&cg, &frame.snapshot(time))?;
            avg.fields()
        })
        .map_err(cg_err)?;
    Fields::from_cg(py, &fields, RunInfo::default())
}

/// Accumulates frames over a time window and gives the time-averaged fields
/// with block standard errors.
///
/// The window ``[t0, t1]`` is cut into ``n_blocks`` blocks of equal length;
/// a frame belongs to the block its time falls in, frames outside the window
/// are ignored. The mean is over all frames; the standard error is the spread
/// of the block means (at least two non-empty blocks are needed, else NaN).
#[pyclass(module = "granum")]
pub struct TimeAverage {
    cg: CoarseGrainer,
    avg: TimeAverager,
}

#[pymethods]
impl TimeAverage {
    /// A new, empty accumulator over the window ``t0 <= t <= t1`` with
    /// ``n_blocks`` blocks; ``box``, ``grid``, ``coordinates``, ``kernel``,
    /// ``width`` and ``cutoff`` as for :func:`granum.coarse_grain`.
    #[new]
    #[pyo3(signature = (
        *, r#box, t0, t1, grid=None, n_blocks=8, coordinates="XZ", kernel="gaussian",
        width=1.0, cutoff=3.0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        r#box: &Bound<'_, PyAny>,
        t0: f64,
        t1: f64,
        grid: Option<&Bound<'_, PyAny>>,
        n_blocks: usize,
        coordinates: &str,
        kernel: &str,
        width: f64,
        cutoff: f64,
    ) -> PyResult<Self> {
        let none = py.None().into_bound(py);
        let cg = coarse_grainer(
            r#box,
            grid.unwrap_or(&none),
            coordinates,
            kernel,
            width,
            cutoff,
        )?;
        let avg = TimeAverager::new(&cg, t0, t1, n_blocks).map_err(cg_err)?;
        Ok(Self { cg, avg })
    }

    /// Adds one frame taken at ``time`` (particle and contact arrays as for
    /// :func:`granum.coarse_grain`); returns False, adding nothing, when
    /// ``time`` is outside the window. The sums run without the GIL.
    #[pyo3(signature = (
        time, positions, velocities, masses, *, torques=None, contact_p=None,
        contact_force=None, contact_branch=None, contact_point=None, contact_kind=None,
        contact_normal=None, contact_couple=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        py: Python<'_>,
        time: f64,
        positions: &Bound<'_, PyAny>,
        velocities: &Bound<'_, PyAny>,
        masses: &Bound<'_, PyAny>,
        torques: Option<&Bound<'_, PyAny>>,
        contact_p: Option<&Bound<'_, PyAny>>,
        contact_force: Option<&Bound<'_, PyAny>>,
        contact_branch: Option<&Bound<'_, PyAny>>,
        contact_point: Option<&Bound<'_, PyAny>>,
        contact_kind: Option<&Bound<'_, PyAny>>,
        contact_normal: Option<&Bound<'_, PyAny>>,
        contact_couple: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        if !time.is_finite() {
            return Err(PyValueError::new_err(format!(
                "time = {time} is not finite"
            )));
        }
        if !self.avg.wants(time) {
            return Ok(false);
        }
        let frame = Frame::read(
            positions,
            velocities,
            masses,
            torques,
            ContactArgs {
                p: contact_p,
                force: contact_force,
                branch: contact_branch,
                point: contact_point,
                kind: contact_kind,
                normal: contact_normal,
                couple: contact_couple,
            },
        )?;
        let (cg, avg) = (&self.cg, &mut self.avg);
        py.detach(|| avg.add_snapshot(cg, &frame.snapshot(time)))
            .map_err(cg_err)
    }

    /// The time-averaged fields of the frames added so far.
    fn fields(&self, py: Python<'_>) -> PyResult<Fields> {
        let avg = &self.avg;
        let f = py.detach(|| avg.fields()).map_err(|e| match e {
            granum_cg::CgError::NoSamples => {
                PyRuntimeError::new_err("no frames in the averaging window yet")
            }
            e => cg_err(e),
        })?;
        Fields::from_cg(py, &f, RunInfo::default())
    }

    /// True when a frame at ``time`` would be added (it lies in the window).
    fn wants(&self, time: f64) -> bool {
        self.avg.wants(time)
    }

    /// Number of frames added.
    #[getter]
    fn n_samples(&self) -> u64 {
        self.avg.n_samples()
    }

    /// Frames added per block.
    #[getter]
    fn block_counts(&self) -> Vec<u64> {
        self.avg.block_counts().to_vec()
    }

    /// The window ``(t0, t1)``.
    #[getter]
    fn window(&self) -> (f64, f64) {
        self.avg.window()
    }

    /// Number of blocks.
    #[getter]
    fn n_blocks(&self) -> usize {
        self.avg.n_blocks()
    }

    /// Adds the frames of another accumulator with the same grid, kernel,
    /// window and blocks (e.g. one filled in another process).
    fn merge(&mut self, other: PyRef<'_, TimeAverage>) -> PyResult<()> {
        self.avg.merge(&other.avg).map_err(cg_err)
    }

    fn __repr__(&self) -> String {
        let (t0, t1) = self.avg.window();
        format!(
            "<granum.TimeAverage window=({t0}, {t1}) blocks={} frames={} kernel={} grid={:?}>",
            self.avg.n_blocks(),
            self.avg.n_samples(),
            self.avg.kernel().name,
            self.avg.grid().shape()
        )
    }
}
