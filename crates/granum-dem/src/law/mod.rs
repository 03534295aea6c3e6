//! The contact law as a composition of four sub-laws (docs/physics.md §1).
//!
//! Evaluation order, as in MercuryDPM: normal, then sliding, rolling and
//! torsion. Each sub-law is a small function that updates its own history
//! spring and *returns* a force or a couple:
//!
//! | sub-law | module | returns |
//! |---|---|---|
//! | linear spring-dashpot normal force | [`normal`] | scalar f_n (not clipped) |
//! | sliding history spring | [`sliding`] | tangential force F_s (added to F) |
//! | rolling history spring (Luding 2008, objective rolling velocity) | [`luding2008_rolling`] | couple D n × F_r |
//! | torsion history spring (Luding 2008) | [`luding2008_torsion`] | couple D F_o |
//!
//! All velocities are the half-step velocities (§2). A friction coefficient of
//! zero skips its branch entirely (no viscous part either); |f_n| = 0 skips all
//! friction.
//!
//! # Adding a sub-law
//!
//! A new sub-law is a function of the [`ContactKinematics`], its parameters
//! and its own history that returns a force or couple; call it from
//! [`evaluate`] and add its spring to [`History`]. Then mirror it in the lane
//! kernel `law/lanes.rs`, which the engine uses for particle pairs whenever
//! all species pairs share one parameter set (the default, `SimConfig::simd`):
//! the same IEEE operations in the same order, branches turned into per-lane
//! selections, no fused multiply-add. Without that step the new sub-law is
//! silently missing from most pair contacts; the test
//! `optimisation_paths_bit_identical` (which compares the lane and the scalar
//! kernels bit for bit) catches it only if it exercises the new branch, so
//! extend that test too.
//!
//! ```
//! use granum_dem::law::ContactKinematics;
//! use granum_dem::DVec3;
//! /// A linear viscous drag on the tangential velocity (no history).
//! fn tangential_drag(kin: &ContactKinematics, eta: f64) -> DVec3 {
//!     -eta * kin.v_t
//! }
//! let kin = ContactKinematics { n: DVec3::Z, r_pi: 1.0, delta: 0.01, d_eff: 0.5,
//!     v_n: 0.0, v_t: DVec3::X, dv: DVec3::ZERO, w_rel: DVec3::ZERO, pair: true };
//! assert_eq!(tangential_drag(&kin, 2.0), DVec3::new(-2.0, 0.0, 0.0));
//! ```

pub(crate) mod lanes;
pub mod luding2008_rolling;
pub mod luding2008_torsion;
pub mod normal;
pub mod sliding;

use crate::species::ContactParams;
use glam::DVec3;

/// The three history springs of one contact (units of length).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct History {
    /// Sliding spring ξ_s.
    pub sliding: DVec3,
    /// Rolling spring ξ_r.
    pub rolling: DVec3,
    /// Torsion spring ξ_o.
    pub torsion: DVec3,
}

impl History {
    /// No stretch in any spring (the state of a new contact).
    pub const ZERO: History = History {
        sliding: DVec3::ZERO,
        rolling: DVec3::ZERO,
        torsion: DVec3::ZERO,
    };
}

/// Geometry and relative motion of one contact, frame P/I (docs/physics.md §1.1–§1.2).
#[derive(Debug, Clone, Copy)]
pub struct ContactKinematics {
    /// Unit normal from I to P.
    pub n: DVec3,
    /// Centre distance r_PI (for a wall: the signed distance s).
    pub r_pi: f64,
    /// Overlap δ > 0.
    pub delta: f64,
    /// Effective diameter D = 2 R_eff.
    pub d_eff: f64,
    /// Normal relative velocity v_rel·n (< 0 approaching).
    pub v_n: f64,
    /// Tangential relative velocity v_rel − v_n n.
    pub v_t: DVec3,
    /// Centre relative velocity Δv = v_P − v_I.
    pub dv: DVec3,
    /// Relative angular velocity ω_P − ω_I.
    pub w_rel: DVec3,
    /// True for particle pairs (the spring rotation correction applies), false for walls.
    pub pair: bool,
}

/// Force on P (F_n + F_s) and couple on P (rolling + torsion).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactOutput {
    /// Force on P, F_n + F_s.
    pub force: DVec3,
    /// Couple on P, rolling + torsion.
    pub couple: DVec3,
    /// Signed normal force f_n = k_n δ − γ_n v_n (not clipped at zero).
    pub f_n: f64,
}

/// Evaluates the full law for one contact and updates its history.
#[inline(always)]
pub fn evaluate(
    p: &ContactParams,
    kin: &ContactKinematics,
    hist: &mut History,
    dt: f64,
) -> ContactOutput {
    let f_n = normal::force(p, kin);
    let mut force = f_n * kin.n;
    let mut couple = DVec3::ZERO;
    let fn_abs = f_n.abs();
    if fn_abs != 0.0 {
        if p.mu_s != 0.0 {
            force += sliding::force(p, kin, &mut hist.sliding, fn_abs, dt);
        }
        if p.mu_r != 0.0 {
            couple += luding2008_rolling::couple(p, kin, &mut hist.rolling, fn_abs, dt);
        }
        if p.mu_t != 0.0 {
            couple += luding2008_torsion::couple(p, kin, &mut hist.torsion, fn_abs, dt);
        }
    }
    ContactOutput { force, couple, f_n }
}

/// The Coulomb test shared by the three history springs (docs/physics.md §1.4 step 4).
///
/// Given the trial force `f_trial = −k ξ − γ v`, returns the limited force and,
/// when it slips, resets the spring so that it is consistent with the limited
/// force: ξ = −(F + γ v)/k. Static and dynamic coefficients are equal.
#[inline(always)]
pub(crate) fn coulomb(
    f_trial: DVec3,
    spring: &mut DVec3,
    k: f64,
    gamma: f64,
    v: DVec3,
    limit: f64,
) -> DVec3 {
    let f2 = f_trial.length_squared();
    if f2 <= limit * limit {
        f_trial
    } else {
        let f = f_trial * (limit / f2.sqrt());
        *spring = -(f + gamma * v) / k;
        f
    }
}
