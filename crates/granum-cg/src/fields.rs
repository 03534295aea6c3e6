//! Derived fields, formed after time averaging (docs/physics.md §4.4–§4.5).
//!
//! From the averaged raw sums ⟨·⟩ of [`crate::sums`] (indices i, j, k ∈ {x, y, z};
//! all tensors stored row-major as `[i][j]`):
//!
//! | field | formula |
//! |-------|---------|
//! | `density` | ρ = ⟨ρ⟩ |
//! | `momentum_density` | j = ⟨j⟩ |
//! | `velocity` | V = ⟨j⟩/⟨ρ⟩ (0 where ⟨ρ⟩ = 0) |
//! | `momentum_flux` | ⟨M⟩ (symmetric, full 3 × 3) |
//! | `contact_stress` | σ^c = ⟨σ^c⟩, first index force, second branch; not symmetric |
//! | `kinetic_stress` | σ^k = ⟨M⟩ − ⟨j⟩⊗⟨j⟩/⟨ρ⟩ (⟨M⟩ where ⟨ρ⟩ = 0) |
//! | `stress` | σ = σ^c + σ^k |
//! | `pressure` | p = tr σ/3 (compression positive) |
//! | `contact_pressure` | tr σ^c/3 |
//! | `density_gradient` | ∂_k ρ = ⟨∂_k ρ⟩ |
//! | `momentum_gradient` | `[i][k]` = ⟨∂_k j_i⟩ |
//! | `velocity_gradient` | `[i][k]` = ∂_k V_i = (⟨∂_k j_i⟩ − V_i ⟨∂_k ρ⟩)/⟨ρ⟩ (0 where ⟨ρ⟩ = 0) |
//! | `dvy_dx` | ∂_x V_y (the study's shear rate) |
//! | `skew_stress` | σ_\[ij\] = ½(σ^c_ij − σ^c_ji) (σ^k is symmetric) |
//! | `k2` | K2 = σ_\[xy\]² + σ_\[yz\]² + σ_\[xz\]² |
//! | `sqrt_k2` | √K2 |
//! | `sqrt_k2_over_p` | √K2/p (0 where p = 0) |
//! | `boundary_force_density` | b = ⟨Σ_boundary F φ(r; c)⟩ |
//! | `torque_density` | t = ⟨Σ_α τ_α φ_α⟩ |
//! | `boundary_couple_density` | m^b = ⟨Σ_boundary T φ(r; c)⟩ |
//! | `contact_stress_axial` | a_k = ε_kij σ^c_ij = (σ^c_yz − σ^c_zy, σ^c_zx − σ^c_xz, σ^c_xy − σ^c_yx) |
//! | `angular_momentum_residual` | R = a − (t − m^b) |
//!
//! **The angular-momentum residual** (docs/physics.md T13(b)). For each contact,
//! F × β equals the sum of the torques it exerts on its free particles minus,
//! for a boundary contact, its couple T (§1.7). Integrated over the whole
//! domain (O coordinates) therefore V a = Σ_α τ_α − Σ_boundary T_c exactly, and
//! R vanishes to round-off. Locally R measures what a couple-stress-free
//! continuum cannot carry: a contact's F × β is spread along its branch by ψ,
//! while the torques sit at the particle centres (and the rolling/torsion
//! couples ±T of a free–free contact at two different centres), so
//! R = −∇·μ up to the smoothing, with μ the (uncomputed) couple stress. It is
//! formed from the averaged sums like every other field.
//!
//! **Gradients of a cut-off kernel.** ∂_k ρ and ∂_k j use the analytic
//! gradient of φ inside its support (as MercuryCG's `GradVelocityField`); the
//! jump of φ at r = c contributes nothing. For a linear field the resulting
//! ∂_k V is therefore κ_d times the true gradient, with
//! κ_d = (1/w²)∫ u_k² φ d^d u; for the Gaussian with c = 3w in 2-D,
//! κ_2 = [2 − (c²/w² + 2) e^{−c²/(2w²)}]/[2(1 − e^{−c²/(2w²)})] = 0.94945. A
//! uniform factor cancels in the study's normalised shear rate ĝ; a grid
//! difference of V has no such factor.
//!
//! Every field comes with a block standard error (see [`crate::average`]).

use crate::coords::Domain;
use crate::grid::{Grid, AXIS_NAMES};
use crate::sums::{raw, RawSums};

/// One derived field on the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Name, as in the module table (also the npz entry name).
    pub name: &'static str,
    /// Unit in the simulation's units (d, m, g).
    pub unit: &'static str,
    /// Shape of the per-point value: `[]` scalar, `[3]` vector, `[3, 3]` tensor.
    pub component_shape: Vec<usize>,
    /// Values, point-major: shape = grid shape ++ component shape, C order.
    pub values: Vec<f64>,
    /// Block standard errors, same layout.
    pub std_error: Vec<f64>,
}

impl Field {
    /// Number of values per grid point.
    pub fn n_components(&self) -> usize {
        self.component_shape.iter().product()
    }
    /// The values at grid point `p`.
    pub fn at(&self, p: usize) -> &[f64] {
        let n = self.n_components();
        &self.values[p * n..(p + 1) * n]
    }
    /// The standard errors at grid point `p`.
    pub fn se_at(&self, p: usize) -> &[f64] {
        let n = self.n_components();
        &self.std_error[p * n..(p + 1) * n]
    }
    /// One component (flat component index) over the grid.
    pub fn component(&self, k: usize) -> Vec<f64> {
        let n = self.n_components();
        self.values.iter().skip(k).step_by(n).copied().collect()
    }
    /// The standard error of one component over the grid.
    pub fn component_se(&self, k: usize) -> Vec<f64> {
        let n = self.n_components();
        self.std_error.iter().skip(k).step_by(n).copied().collect()
    }
}

/// A grid axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The axis: "x", "y" or "z".
    pub name: &'static str,
    /// Cell-midpoint coordinates along the axis, increasing, in d.
    pub values: Vec<f64>,
}

/// Metadata of a set of fields.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldsMeta {
    /// Kernel name (`gaussian`, `lucy`).
    pub kernel: String,
    /// Kernel width parameter in d (Gaussian: the standard deviation w of
    /// each Cartesian component; compact kernels: their radius).
    pub width: f64,
    /// Kernel cut-off radius c in d.
    pub cutoff: f64,
    /// Coordinate system name (`XZ` for the study, `Z`, `X`, `XYZ`, `O`).
    pub coordinates: String,
    /// Averaging window [t0, t1] in (d/g)^(1/2), both ends inclusive.
    pub window: [f64; 2],
    /// Number of samples (sampled time steps) averaged.
    pub n_samples: u64,
    /// Number of time blocks the window is cut into.
    pub n_blocks: usize,
    /// Number of non-empty blocks (used for the standard errors).
    pub n_blocks_used: usize,
    /// Number of samples in each block, in block order.
    pub block_samples: Vec<u64>,
    /// Time of the first sample averaged, in (d/g)^(1/2).
    pub first_sample_time: f64,
    /// Time of the last sample averaged, in (d/g)^(1/2).
    pub last_sample_time: f64,
    /// Extent of the averaged directions every sum was divided by: L_y in d
    /// for XZ, the box volume in d³ for O, 1 for XYZ.
    pub divisor: f64,
    /// Domain in d (grid extent along resolved axes, averaged extent along
    /// the others).
    pub domain: Domain,
}

/// A named array view for writers: `name`, `shape` (C order), data, unit.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldArray<'a> {
    /// Entry name (`<field>` or `<field>_se`, or an axis name).
    pub name: String,
    /// Shape, C order: the grid shape followed by the component shape (the
    /// point count for an axis).
    pub shape: Vec<usize>,
    /// Values in C order over `shape`.
    pub data: &'a [f64],
    /// Unit in the simulation's units (d, m, g), as [`Field::unit`]; `d` for an
    /// axis.
    pub unit: &'static str,
}

/// Time-averaged derived fields with standard errors on a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Fields {
    /// Kernel, window, blocks and domain the fields were made with.
    pub meta: FieldsMeta,
    /// The grid the fields are given on.
    pub grid: Grid,
    /// The resolved axes with their coordinates.
    pub axes: Vec<Axis>,
    /// The fields, in the order of the module table.
    pub fields: Vec<Field>,
}

struct Spec {
    name: &'static str,
    unit: &'static str,
    shape: &'static [usize],
}

const STRESS: &str = "m g d^-2";
const SPECS: &[Spec] = &[
    Spec {
        name: "density",
        unit: "m d^-3",
        shape: &[],
    },
    Spec {
        name: "momentum_density",
        unit: "m d^-3 (g d)^(1/2)",
        shape: &[3],
    },
    Spec {
        name: "velocity",
        unit: "(g d)^(1/2)",
        shape: &[3],
    },
    Spec {
        name: "momentum_flux",
        unit: STRESS,
        shape: &[3, 3],
    },
    Spec {
        name: "contact_stress",
        unit: STRESS,
        shape: &[3, 3],
    },
    Spec {
        name: "kinetic_stress",
        unit: STRESS,
        shape: &[3, 3],
    },
    Spec {
        name: "stress",
        unit: STRESS,
        shape: &[3, 3],
    },
    Spec {
        name: "pressure",
        unit: STRESS,
        shape: &[],
    },
    Spec {
        name: "contact_pressure",
        unit: STRESS,
        shape: &[],
    },
    Spec {
        name: "density_gradient",
        unit: "m d^-4",
        shape: &[3],
    },
    Spec {
        name: "momentum_gradient",
        unit: "m d^-4 (g d)^(1/2)",
        shape: &[3, 3],
    },
    Spec {
        name: "velocity_gradient",
        unit: "(g/d)^(1/2)",
        shape: &[3, 3],
    },
    Spec {
        name: "dvy_dx",
        unit: "(g/d)^(1/2)",
        shape: &[],
    },
    Spec {
        name: "skew_stress",
        unit: STRESS,
        shape: &[3, 3],
    },
    Spec {
        name: "k2",
        unit: "(m g d^-2)^2",
        shape: &[],
    },
    Spec {
        name: "sqrt_k2",
        unit: STRESS,
        shape: &[],
    },
    Spec {
        name: "sqrt_k2_over_p",
        unit: "1",
        shape: &[],
    },
    Spec {
        name: "boundary_force_density",
        unit: "m g d^-3",
        shape: &[3],
    },
    Spec {
        name: "torque_density",
        unit: STRESS,
        shape: &[3],
    },
    Spec {
        name: "boundary_couple_density",
        unit: STRESS,
        shape: &[3],
    },
    Spec {
        name: "contact_stress_axial",
        unit: STRESS,
        shape: &[3],
    },
    Spec {
        name: "angular_momentum_residual",
        unit: STRESS,
        shape: &[3],
    },
];

/// Number of derived values per grid point.
const ND: usize = 94;

/// Names of all derived fields, in output order.
pub fn field_names() -> Vec<&'static str> {
    SPECS.iter().map(|s| s.name).collect()
}

/// Derived values of one grid point from its averaged raw block, in the order
/// of `SPECS`.
#[allow(clippy::needless_range_loop)] // index notation mirrors the formulas
fn derive(r: &[f64], out: &mut Vec<f64>) {
    out.clear();
    let rho = r[raw::RHO];
    let j = [r[raw::J], r[raw::J + 1], r[raw::J + 2]];
    let ms = &r[raw::M..raw::M + 6];
    let m = [
        [ms[0], ms[1], ms[2]],
        [ms[1], ms[3], ms[4]],
        [ms[2], ms[4], ms[5]],
    ];
    let gr = [r[raw::GRAD_RHO], r[raw::GRAD_RHO + 1], r[raw::GRAD_RHO + 2]];
    let gj = |i: usize, k: usize| r[raw::GRAD_J + 3 * i + k];
    let sc = |i: usize, k: usize| r[raw::SIGMA_C + 3 * i + k];
    let has = rho > 0.0;
    let v = if has {
        [j[0] / rho, j[1] / rho, j[2] / rho]
    } else {
        [0.0; 3]
    };
    out.push(rho);
    out.extend_from_slice(&j);
    out.extend_from_slice(&v);
    for row in &m {
        out.extend_from_slice(row);
    }
    for i in 0..3 {
        for k in 0..3 {
            out.push(sc(i, k));
        }
    }
    let mut sk = [[0.0; 3]; 3];
    for i in 0..3 {
        for k in 0..3 {
            sk[i][k] = if has {
                m[i][k] - j[i] * j[k] / rho
            } else {
                m[i][k]
            };
            out.push(sk[i][k]);
        }
    }
    let mut tr = 0.0;
    for i in 0..3 {
        for k in 0..3 {
            let s = sc(i, k) + sk[i][k];
            if i == k {
                tr += s;
            }
            out.push(s);
        }
    }
    let p = tr / 3.0;
    out.push(p);
    out.push((sc(0, 0) + sc(1, 1) + sc(2, 2)) / 3.0);
    out.extend_from_slice(&gr);
    for i in 0..3 {
        for k in 0..3 {
            out.push(gj(i, k));
        }
    }
    let mut gv = [[0.0; 3]; 3];
    for i in 0..3 {
        for k in 0..3 {
            gv[i][k] = if has {
                (gj(i, k) - v[i] * gr[k]) / rho
            } else {
                0.0
            };
            out.push(gv[i][k]);
        }
    }
    out.push(gv[1][0]);
    for i in 0..3 {
        for k in 0..3 {
            out.push(0.5 * (sc(i, k) - sc(k, i)));
        }
    }
    let sxy = 0.5 * (sc(0, 1) - sc(1, 0));
    let syz = 0.5 * (sc(1, 2) - sc(2, 1));
    let sxz = 0.5 * (sc(0, 2) - sc(2, 0));
    let k2 = sxy * sxy + syz * syz + sxz * sxz;
    out.push(k2);
    out.push(k2.sqrt());
    out.push(if p != 0.0 { k2.sqrt() / p } else { 0.0 });
    let b = &r[raw::B..raw::B + 3];
    let t = &r[raw::TORQUE..raw::TORQUE + 3];
    let bc = &r[raw::BC..raw::BC + 3];
    out.extend_from_slice(b);
    out.extend_from_slice(t);
    out.extend_from_slice(bc);
    let ax = [
        sc(1, 2) - sc(2, 1),
        sc(2, 0) - sc(0, 2),
        sc(0, 1) - sc(1, 0),
    ];
    out.extend_from_slice(&ax);
    for k in 0..3 {
        out.push(ax[k] - (t[k] - bc[k]));
    }
    debug_assert_eq!(out.len(), ND);
}

impl Fields {
    /// Derived fields from the window-average raw sums `mean` and the per-block
    /// average raw sums `blocks` (non-empty blocks only).
    pub fn from_raw(grid: &Grid, meta: FieldsMeta, mean: &RawSums, blocks: &[RawSums]) -> Fields {
        let np = grid.n_points();
        assert_eq!(mean.n_points, np);
        let mut values = vec![0.0; np * ND];
        let mut se = vec![f64::NAN; np * ND];
        let nb = blocks.len();
        let mut tmp = Vec::with_capacity(ND);
        let mut bvals = vec![0.0; nb * ND];
        for p in 0..np {
            derive(mean.point(p), &mut tmp);
            values[p * ND..(p + 1) * ND].copy_from_slice(&tmp);
            if nb < 2 {
                continue;
            }
            for (b, blk) in blocks.iter().enumerate() {
                derive(blk.point(p), &mut tmp);
                bvals[b * ND..(b + 1) * ND].copy_from_slice(&tmp);
            }
            for k in 0..ND {
                let mean_b = (0..nb).map(|b| bvals[b * ND + k]).sum::<f64>() / nb as f64;
                let ss = (0..nb)
                    .map(|b| (bvals[b * ND + k] - mean_b).powi(2))
                    .sum::<f64>();
                se[p * ND + k] = (ss / (nb - 1) as f64).sqrt() / (nb as f64).sqrt();
            }
        }
        let mut fields = Vec::with_capacity(SPECS.len());
        let mut off = 0;
        for s in SPECS {
            let nc: usize = s.shape.iter().product();
            let mut fv = Vec::with_capacity(np * nc);
            let mut fs = Vec::with_capacity(np * nc);
            for p in 0..np {
                fv.extend_from_slice(&values[p * ND + off..p * ND + off + nc]);
                fs.extend_from_slice(&se[p * ND + off..p * ND + off + nc]);
            }
            fields.push(Field {
                name: s.name,
                unit: s.unit,
                component_shape: s.shape.to_vec(),
                values: fv,
                std_error: fs,
            });
            off += nc;
        }
        debug_assert_eq!(off, ND);
        let axes = grid
            .resolved_axes()
            .into_iter()
            .map(|k| Axis {
                name: AXIS_NAMES[k],
                values: grid.axis_values(k),
            })
            .collect();
        Fields {
            meta,
            grid: grid.clone(),
            axes,
            fields,
        }
    }

    /// The field called `name`.
    pub fn get(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// Shape of a scalar field (the resolved axes' point counts).
    pub fn grid_shape(&self) -> Vec<usize> {
        self.grid.shape()
    }

    /// Every array for a writer: the axes (unit d), then each field and its
    /// standard error (`<name>_se`), with C-order shapes grid ++ components.
    pub fn arrays(&self) -> Vec<FieldArray<'_>> {
        let mut out = Vec::new();
        for a in &self.axes {
            out.push(FieldArray {
                name: a.name.to_string(),
                shape: vec![a.values.len()],
                data: &a.values,
                unit: "d",
            });
        }
        let gs = self.grid_shape();
        for f in &self.fields {
            let mut shape = gs.clone();
            shape.extend_from_slice(&f.component_shape);
            out.push(FieldArray {
                name: f.name.to_string(),
                shape: shape.clone(),
                data: &f.values,
                unit: f.unit,
            });
            out.push(FieldArray {
                name: format!("{}_se", f.name),
                shape,
                data: &f.std_error,
                unit: f.unit,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sums::NRAW;

    #[test]
    fn spec_sizes_add_up() {
        let n: usize = SPECS
            .iter()
            .map(|s| s.shape.iter().product::<usize>())
            .sum();
        assert_eq!(n, ND);
        let mut out = Vec::new();
        derive(&[0.0; NRAW], &mut out);
        assert_eq!(out.len(), ND);
        assert!(out.iter().all(|x| *x == 0.0));
    }
}
