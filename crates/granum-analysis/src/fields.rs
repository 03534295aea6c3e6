//! The input of the analysis: time-averaged fields on an x-z grid, their
//! checks, the mean of block fields and the strain rate by central
//! differences.

use serde::{Deserialize, Serialize};

use super::options::AnalysisError;

/// Time-averaged fields on an x–z grid (y averaged), row-major: value at
/// `(x[ix], z[iz])` is element `iz * x.len() + ix`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct XzFields {
    /// Grid x coordinates, strictly increasing (nx ≥ 3).
    pub x: Vec<f64>,
    /// Grid z coordinates, strictly increasing (nz ≥ 1).
    pub z: Vec<f64>,
    /// Velocity V_y (carried for plots and for [`central_difference_dvydx`]).
    pub vy: Vec<f64>,
    /// Strain rate ∂ₓV_y (docs/physics.md §4.4; analytic kernel derivative preferred).
    pub dvydx: Vec<f64>,
    /// Skew part `σ_[xy]` of the contact stress.
    pub skew_xy: Vec<f64>,
    /// Skew part `σ_[yz]`.
    pub skew_yz: Vec<f64>,
    /// Skew part `σ_[xz]`.
    pub skew_xz: Vec<f64>,
    /// Pressure p = tr σ / 3, positive in compression.
    pub p: Vec<f64>,
    /// Mass density of the flowing particles (fixed particles excluded).
    pub density: Vec<f64>,
    /// Optional standard error of `dvydx` per grid point. When given, a row whose grid
    /// maximum is not significant (below `peak_significance` standard errors) has no
    /// band. Errors of the derived quantities come from block averages instead, because
    /// they are non-linear in the fields.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dvydx_stderr: Option<Vec<f64>>,
}

impl XzFields {
    /// Number of x grid points.
    pub fn nx(&self) -> usize {
        self.x.len()
    }

    /// Number of z grid points.
    pub fn nz(&self) -> usize {
        self.z.len()
    }

    /// Index of `(ix, iz)` in the row-major fields.
    pub fn index(&self, ix: usize, iz: usize) -> usize {
        iz * self.x.len() + ix
    }

    /// A field of this grid filled with zeros (convenience for building inputs).
    pub fn zeros(x: Vec<f64>, z: Vec<f64>) -> Self {
        let n = x.len() * z.len();
        Self {
            x,
            z,
            vy: vec![0.0; n],
            dvydx: vec![0.0; n],
            skew_xy: vec![0.0; n],
            skew_yz: vec![0.0; n],
            skew_xz: vec![0.0; n],
            p: vec![0.0; n],
            density: vec![0.0; n],
            dvydx_stderr: None,
        }
    }

    /// Checks the grid and the field lengths.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if self.x.len() < 3 {
            return Err(AnalysisError::Grid(format!(
                "need at least 3 x points, got {}",
                self.x.len()
            )));
        }
        if self.z.is_empty() {
            return Err(AnalysisError::Grid("no z points".into()));
        }
        for (name, g) in [("x", &self.x), ("z", &self.z)] {
            if g.iter().any(|v| !v.is_finite()) || g.windows(2).any(|w| w[1] <= w[0]) {
                return Err(AnalysisError::Grid(format!(
                    "{name} must be finite and strictly increasing"
                )));
            }
        }
        let expected = self.x.len() * self.z.len();
        let mut fields: Vec<(&'static str, &Vec<f64>)> = vec![
            ("vy", &self.vy),
            ("dvydx", &self.dvydx),
            ("skew_xy", &self.skew_xy),
            ("skew_yz", &self.skew_yz),
            ("skew_xz", &self.skew_xz),
            ("p", &self.p),
            ("density", &self.density),
        ];
        if let Some(se) = &self.dvydx_stderr {
            fields.push(("dvydx_stderr", se));
        }
        for (field, v) in fields {
            if v.len() != expected {
                return Err(AnalysisError::Shape {
                    field,
                    got: v.len(),
                    expected,
                });
            }
        }
        Ok(())
    }

    pub(super) fn same_grid(&self, other: &XzFields) -> bool {
        self.x == other.x && self.z == other.z
    }

    /// Arithmetic mean of equal-weight block fields on one grid.
    ///
    /// Exact for the fields linear in the raw CG sums (skew stress, contact pressure);
    /// only approximate for V_y and ∂ₓV_y, which are ratios (docs/physics.md §4.4). Prefer the
    /// full-window fields from the coarse-graining when they exist. Standard errors are
    /// dropped.
    pub fn mean_of(blocks: &[XzFields]) -> Result<XzFields, AnalysisError> {
        let first = blocks.first().ok_or(AnalysisError::NoBlocks)?;
        first.validate()?;
        let mut out = XzFields::zeros(first.x.clone(), first.z.clone());
        for (b, blk) in blocks.iter().enumerate() {
            blk.validate()?;
            if !first.same_grid(blk) {
                return Err(AnalysisError::BlockGrid { block: b });
            }
            let pairs: [(&mut Vec<f64>, &Vec<f64>); 7] = [
                (&mut out.vy, &blk.vy),
                (&mut out.dvydx, &blk.dvydx),
                (&mut out.skew_xy, &blk.skew_xy),
                (&mut out.skew_yz, &blk.skew_yz),
                (&mut out.skew_xz, &blk.skew_xz),
                (&mut out.p, &blk.p),
                (&mut out.density, &blk.density),
            ];
            for (acc, v) in pairs {
                for (a, b) in acc.iter_mut().zip(v) {
                    *a += b;
                }
            }
        }
        let inv = 1.0 / blocks.len() as f64;
        for f in [
            &mut out.vy,
            &mut out.dvydx,
            &mut out.skew_xy,
            &mut out.skew_yz,
            &mut out.skew_xz,
            &mut out.p,
            &mut out.density,
        ] {
            f.iter_mut().for_each(|v| *v *= inv);
        }
        Ok(out)
    }
}

/// ∂ₓV_y by central differences on the (possibly non-uniform) x grid, one-sided at the
/// two ends; same row-major layout as `vy`. An alternative to the analytic kernel
/// derivative (docs/physics.md §4.4); note that on a 0.6 d grid it broadens narrow bands.
pub fn central_difference_dvydx(x: &[f64], vy: &[f64]) -> Vec<f64> {
    let nx = x.len();
    let mut out = vec![0.0; vy.len()];
    if nx < 2 {
        return out;
    }
    for (row_in, row_out) in vy.chunks(nx).zip(out.chunks_mut(nx)) {
        if row_in.len() < nx {
            break;
        }
        for (i, out) in row_out.iter_mut().enumerate() {
            let (a, b) = if i == 0 {
                (0, 1)
            } else if i == nx - 1 {
                (nx - 2, nx - 1)
            } else {
                (i - 1, i + 1)
            };
            *out = (row_in[b] - row_in[a]) / (x[b] - x[a]);
        }
    }
    out
}
