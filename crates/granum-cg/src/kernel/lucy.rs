//! Lucy's compact polynomial kernel, which uses the provided point weights
//! and Gauss-Legendre line integrals.

use std::f64::consts::PI;

use crate::CgError;

use super::generic::Kernel;

/// Lucy's compact polynomial kernel, φ ∝ (1 + 3ρ)(1 − ρ)³ with ρ = r/c ≤ 1
/// (C², support radius c). Line integrals by Gauss–Legendre (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Lucy {
    c: f64,
}

impl Lucy {
    /// Lucy kernel of radius c.
    pub fn new(c: f64) -> Result<Lucy, CgError> {
        if !(c.is_finite() && c > 0.0) {
            return Err(CgError::InvalidKernel(format!(
                "Lucy needs finite c > 0, got {c}"
            )));
        }
        Ok(Lucy { c })
    }
}

impl Kernel for Lucy {
    fn name(&self) -> &str {
        "lucy"
    }
    fn width(&self) -> f64 {
        self.c
    }
    fn cutoff(&self) -> f64 {
        self.c
    }
    fn norm(&self, dim: usize) -> f64 {
        let c = self.c;
        match dim {
            0 => 1.0,
            1 => 5.0 / (4.0 * c),
            2 => 5.0 / (PI * c * c),
            _ => 105.0 / (16.0 * PI * c * c * c),
        }
    }
    fn profile(&self, r2: f64) -> f64 {
        let rho = r2.sqrt() / self.c;
        (1.0 + 3.0 * rho) * (1.0 - rho).powi(3)
    }
    fn profile_grad(&self, r2: f64, _f: f64) -> f64 {
        // d/dr f = −12 ρ (1 − ρ)²/c, so (1/r) df/dr = −12 (1 − ρ)²/c².
        let rho = r2.sqrt() / self.c;
        -12.0 * (1.0 - rho).powi(2) / (self.c * self.c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lucy_gradient_matches_finite_difference() {
        let k = Lucy::new(2.0).unwrap();
        for &r in &[0.1, 0.7, 1.5, 1.99] {
            let h = 1e-6;
            let fd = (k.profile((r + h) * (r + h)) - k.profile((r - h) * (r - h))) / (2.0 * h);
            let an = k.profile_grad(r * r, k.profile(r * r)) * r;
            assert!((fd - an).abs() < 1e-8, "{r}: {fd} {an}");
        }
    }
}
