//! The time-step check: collision times of every mode (docs/physics.md §1.9).
//!
//! Collision times per mode for two bodies with inverse masses m⁻¹, inverse
//! moments of inertia I⁻¹ and radii r (fixed bodies and walls: m⁻¹ = I⁻¹ = 0):
//!
//! | mode | Σ (inverse inertia of the mode) |
//! |---|---|
//! | normal | m₁⁻¹ + m₂⁻¹ |
//! | sliding | m₁⁻¹ + m₂⁻¹ + r₁² I₁⁻¹ + r₂² I₂⁻¹ |
//! | rolling, torsion | D² (I₁⁻¹ + I₂⁻¹), D = 2 R_eff |
//!
//! With ω₀² = k Σ and η = γ Σ / 2, t_c = π / sqrt(ω₀² − η²) (π/ω₀ when
//! overdamped). The step must not exceed t_c/5 of the shortest mode.

use crate::particles::{Kind, Particles};
use crate::species::{ContactParams, SpeciesTable};
use crate::walls::FlatWall;
use std::f64::consts::PI;

/// One collision-time estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeTime {
    /// Collision time t_c.
    pub tc: f64,
    /// Which bodies and mode.
    pub what: String,
}

/// Collision times of every size/species combination present.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepLimit {
    /// The shortest collision time (none when nothing can interact).
    pub shortest: Option<ModeTime>,
    /// Every combination examined.
    pub all: Vec<ModeTime>,
}

impl StepLimit {
    /// The largest stable step t_c/5 (infinite when nothing interacts).
    pub fn max_stable_dt(&self) -> f64 {
        self.shortest.as_ref().map_or(f64::INFINITY, |m| m.tc / 5.0)
    }
}

#[derive(Clone, Copy)]
struct Body {
    inv_m: f64,
    inv_i: f64,
    r: f64,
    species: u16,
    label: &'static str,
}

/// Contact duration of one mode; `sum` is the mode's summed inverse inertia.
pub fn mode_time(k: f64, gamma: f64, sum: f64) -> f64 {
    let w0 = k * sum;
    let eta = 0.5 * gamma * sum;
    let wd2 = w0 - eta * eta;
    let tc = if wd2 > 0.0 {
        PI / wd2.sqrt()
    } else {
        PI / w0.sqrt()
    };
    if eta > 0.0 {
        tc.min(5.0 / eta)
    } else {
        tc
    }
}

fn pair_times(a: Body, b: Option<Body>, par: &ContactParams, out: &mut Vec<ModeTime>) {
    let (bi_m, bi_i, rb, lab) = match b {
        Some(b) => (b.inv_m, b.inv_i, b.r, b.label),
        None => (0.0, 0.0, f64::INFINITY, "wall"),
    };
    let reff = if rb.is_finite() {
        a.r * rb / (a.r + rb)
    } else {
        a.r
    };
    let d = 2.0 * reff;
    let lin = a.inv_m + bi_m;
    let rb2 = if rb.is_finite() { rb * rb * bi_i } else { 0.0 };
    let ang = d * d * (a.inv_i + bi_i);
    let rb_txt = if rb.is_finite() {
        format!("{rb:.4}")
    } else {
        "-".into()
    };
    let mut push = |mode: &str, k: f64, g: f64, s: f64| {
        if k > 0.0 && s > 0.0 {
            out.push(ModeTime {
                tc: mode_time(k, g, s),
                what: format!(
                    "{} r={:.4} vs {} r={}, {} mode",
                    a.label, a.r, lab, rb_txt, mode
                ),
            });
        }
    };
    push("normal", par.k_n, par.gamma_n, lin);
    if par.mu_s > 0.0 {
        push(
            "sliding",
            par.k_s,
            par.gamma_s,
            lin + a.r * a.r * a.inv_i + rb2,
        );
    }
    if par.mu_r > 0.0 {
        push("rolling", par.k_r, par.gamma_r, ang);
    }
    if par.mu_t > 0.0 {
        push("torsion", par.k_t, par.gamma_t, ang);
    }
}

/// Examines the smallest and largest particle of each species and kind.
pub fn step_limit(p: &Particles, species: &SpeciesTable, walls: &[FlatWall]) -> StepLimit {
    let mut bodies: Vec<Body> = Vec::new();
    for s in 0..species.len() as u16 {
        for kind in [Kind::Free, Kind::Fixed] {
            let mut lo: Option<usize> = None;
            let mut hi: Option<usize> = None;
            for k in 0..p.len() {
                if p.species[k] != s || p.kind[k] != kind {
                    continue;
                }
                if lo.is_none_or(|l| p.radius[k] < p.radius[l]) {
                    lo = Some(k);
                }
                if hi.is_none_or(|h| p.radius[k] > p.radius[h]) {
                    hi = Some(k);
                }
            }
            for k in [lo, hi].into_iter().flatten() {
                let free = kind == Kind::Free;
                bodies.push(Body {
                    inv_m: if free { 1.0 / p.mass[k] } else { 0.0 },
                    inv_i: if free { 1.0 / p.inertia(k) } else { 0.0 },
                    r: p.radius[k],
                    species: s,
                    label: if free {
                        "free particle"
                    } else {
                        "fixed particle"
                    },
                });
            }
        }
    }
    let mut all = Vec::new();
    for (ia, a) in bodies.iter().enumerate() {
        if a.inv_m == 0.0 {
            continue;
        }
        for b in bodies.iter().skip(ia) {
            pair_times(*a, Some(*b), species.get(a.species, b.species), &mut all);
        }
        for b in bodies.iter().take(ia) {
            if b.inv_m == 0.0 {
                pair_times(*a, Some(*b), species.get(a.species, b.species), &mut all);
            }
        }
        for w in walls {
            pair_times(*a, None, species.get(a.species, w.species), &mut all);
        }
    }
    let shortest = all.iter().min_by(|x, y| x.tc.total_cmp(&y.tc)).cloned();
    StepLimit { shortest, all }
}

/// Collision time of the normal mode for effective mass `m_eff` (docs/physics.md §1.9).
pub fn collision_time(k_n: f64, gamma_n: f64, m_eff: f64) -> f64 {
    PI / (k_n / m_eff - (gamma_n / (2.0 * m_eff)).powi(2)).sqrt()
}

/// Normal restitution coefficient for effective mass `m_eff`.
pub fn restitution(k_n: f64, gamma_n: f64, m_eff: f64) -> f64 {
    (-gamma_n * collision_time(k_n, gamma_n, m_eff) / (2.0 * m_eff)).exp()
}
