//! Contact parameters per species pair, precomputed into a dense table.
//!
//! Mixing rule: none is applied implicitly. `SpeciesTable::uniform` sets every
//! pair to the same parameters (the study has a single material);
//! `set_pair` overrides one unordered pair. Particle–wall contacts look up
//! the pair (particle species, wall species).

/// Parameters of the four sub-laws (docs/physics.md §1.3–§1.6, §1.9).
///
/// Stiffnesses in force/length, dissipations in force/velocity, friction
/// coefficients dimensionless. Static and dynamic coefficients are equal.
/// A zero friction coefficient switches that sub-law off entirely.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Normal stiffness.
    pub k_n: f64,
    /// Normal dissipation.
    pub gamma_n: f64,
    /// Sliding stiffness.
    pub k_s: f64,
    /// Sliding dissipation.
    pub gamma_s: f64,
    /// Sliding friction coefficient.
    pub mu_s: f64,
    /// Rolling stiffness.
    pub k_r: f64,
    /// Rolling dissipation.
    pub gamma_r: f64,
    /// Rolling friction coefficient.
    pub mu_r: f64,
    /// Torsion stiffness.
    pub k_t: f64,
    /// Torsion dissipation.
    pub gamma_t: f64,
    /// Torsion friction coefficient.
    pub mu_t: f64,
}

impl ContactParams {
    /// The study's material: k_s = 2/7 k_n, k_r = k_t = 2/5 k_n, all
    /// dissipations `gamma`, friction coefficients as given.
    pub fn study(k_n: f64, gamma: f64, mu_s: f64, mu_r: f64, mu_t: f64) -> Self {
        Self {
            k_n,
            gamma_n: gamma,
            k_s: 2.0 / 7.0 * k_n,
            gamma_s: gamma,
            mu_s,
            k_r: 0.4 * k_n,
            gamma_r: gamma,
            mu_r,
            k_t: 0.4 * k_n,
            gamma_t: gamma,
            mu_t,
        }
    }

    /// Normal spring only (no friction of any kind).
    pub fn frictionless(k_n: f64, gamma_n: f64) -> Self {
        Self {
            k_n,
            gamma_n,
            k_s: 0.0,
            gamma_s: 0.0,
            mu_s: 0.0,
            k_r: 0.0,
            gamma_r: 0.0,
            mu_r: 0.0,
            k_t: 0.0,
            gamma_t: 0.0,
            mu_t: 0.0,
        }
    }

    /// Checks signs and that every active friction sub-law has a spring.
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            ("k_n", self.k_n),
            ("gamma_n", self.gamma_n),
            ("k_s", self.k_s),
            ("gamma_s", self.gamma_s),
            ("mu_s", self.mu_s),
            ("k_r", self.k_r),
            ("gamma_r", self.gamma_r),
            ("mu_r", self.mu_r),
            ("k_t", self.k_t),
            ("gamma_t", self.gamma_t),
            ("mu_t", self.mu_t),
        ];
        for (name, v) in all {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("{name} = {v} must be finite and >= 0"));
            }
        }
        if self.k_n <= 0.0 {
            return Err("k_n must be > 0".into());
        }
        for (mu, k, name) in [
            (self.mu_s, self.k_s, "sliding"),
            (self.mu_r, self.k_r, "rolling"),
            (self.mu_t, self.k_t, "torsion"),
        ] {
            if mu > 0.0 && k <= 0.0 {
                return Err(format!(
                    "{name} friction coefficient {mu} > 0 needs a {name} spring stiffness > 0"
                ));
            }
        }
        Ok(())
    }
}

/// Dense table of parameters for every unordered species pair.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeciesTable {
    n: usize,
    table: Vec<ContactParams>,
}

impl SpeciesTable {
    /// `n` species, every pair with the same parameters.
    pub fn uniform(n: usize, p: ContactParams) -> Self {
        Self {
            n,
            table: vec![p; n * n],
        }
    }

    /// Number of species.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when no species are defined.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Overrides the pair (a, b) and (b, a).
    pub fn set_pair(&mut self, a: usize, b: usize, p: ContactParams) {
        self.table[a * self.n + b] = p;
        self.table[b * self.n + a] = p;
    }

    /// Parameters of the pair (a, b).
    #[inline(always)]
    pub fn get(&self, a: u16, b: u16) -> &ContactParams {
        &self.table[a as usize * self.n + b as usize]
    }

    /// Validates every entry.
    pub fn validate(&self) -> Result<(), String> {
        for a in 0..self.n {
            for b in 0..self.n {
                self.table[a * self.n + b]
                    .validate()
                    .map_err(|e| format!("species pair ({a}, {b}): {e}"))?;
            }
        }
        Ok(())
    }
}
