//! Quantities derived from a scenario: radii, mean mass, collision time, time step,
//! particle counts and the stiffest contact mode.

use super::limits::WALL_STAGE_FACTOR;
use super::schema::{Count, Scenario};

impl Scenario {
    /// Smallest radius of the distribution (docs/physics.md §3.2).
    pub fn r_min(&self) -> f64 {
        let s = self.particles.size_ratio;
        0.5 * self.particles.diameter * (4.0 / ((s * s + 1.0) * (s + 1.0))).cbrt()
    }

    /// Largest radius of the distribution.
    pub fn r_max(&self) -> f64 {
        self.particles.size_ratio * self.r_min()
    }

    /// Mass of a particle of the mean volume (1 for the paper's values).
    pub fn mean_mass(&self) -> f64 {
        let d = self.particles.diameter;
        self.particles.density * std::f64::consts::PI / 6.0 * d * d * d
    }

    /// Collision time of two mean particles (m_eff = m/2, docs/physics.md §1.9); NaN for
    /// an overdamped contact.
    pub fn collision_time(&self) -> f64 {
        let m_eff = 0.5 * self.mean_mass();
        let eta = self.contact.gamma_n / (2.0 * m_eff);
        std::f64::consts::PI / (self.contact.k_n / m_eff - eta * eta).sqrt()
    }

    /// The integration time step, `dt_over_tc · t_c`.
    pub fn time_step(&self) -> f64 {
        self.time.dt_over_tc * self.collision_time()
    }

    /// Flow particles inserted in the fill stage.
    pub fn n_flow(&self) -> u64 {
        match self.particles.n_flow {
            Count::Fixed(n) => n,
            Count::Auto => round_count(self.flow_volume()),
        }
    }

    /// Particles poured in the wall-making stage.
    pub fn n_wall_stage(&self) -> u64 {
        match self.particles.n_wall_stage {
            Count::Fixed(n) => n,
            Count::Auto => round_count(WALL_STAGE_FACTOR * self.flow_volume()),
        }
    }

    /// W·L·H in d³.
    pub fn flow_volume(&self) -> f64 {
        self.geometry.width * self.geometry.length * self.geometry.height
    }

    /// Ratio of the stiffest active mode's frequency to the normal mode's, and the
    /// key that sets it (`None` for the normal mode). With the paper's ratios every
    /// mode has the normal frequency (docs/physics.md §1.9): sliding ω² ∝ (7/2) k_s,
    /// rolling and torsion ω² ∝ (5/2) k_r, k_t (torsion taken like rolling). A branch
    /// whose μ is 0 is skipped by the contact law and does not count.
    pub fn stiffest_mode(&self) -> (f64, Option<&'static str>) {
        let c = &self.contact;
        let mut best = (1.0, None);
        let modes = [
            (c.mu_s, 3.5 * c.k_s_over_k_n, "contact.k_s_over_k_n"),
            (c.mu_r, 2.5 * c.k_r_over_k_n, "contact.k_r_over_k_n"),
            (c.mu_t, 2.5 * c.k_t_over_k_n, "contact.k_t_over_k_n"),
        ];
        for (mu, ratio2, key) in modes {
            if mu > 0.0 && ratio2.sqrt() > best.0 {
                best = (ratio2.sqrt(), Some(key));
            }
        }
        best
    }
}

fn round_count(x: f64) -> u64 {
    if x.is_finite() && x > 0.0 {
        // Saturating cast: anything beyond u64 is refused by validation anyway.
        x.round() as u64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Preset;

    #[test]
    fn paper_derived_numbers() {
        let s = Preset::Paper.scenario();
        assert_eq!(s.n_flow(), 18000);
        assert_eq!(s.n_wall_stage(), 32400);
        assert!((s.r_min() - 0.440559).abs() < 1e-6);
        assert!((s.r_max() - 0.555070).abs() < 1e-6);
        assert!((s.mean_mass() - 1.0).abs() < 1e-14);
        assert!((s.collision_time() - 0.049712).abs() < 1e-6);
        assert_eq!(s.stiffest_mode().1, None);
        assert!((s.stiffest_mode().0 - 1.0).abs() < 1e-12);
    }
}
