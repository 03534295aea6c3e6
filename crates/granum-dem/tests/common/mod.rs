//! Helpers shared by the verification tests (docs/physics.md §5).
//!
//! Default set-up of §5: k_n = 2000, γ_n = 2.5, r = 0.5, m = 1 (mass 8 r³),
//! Δt = t_c/50 of the mean pair.

#![allow(dead_code)]

use granum_dem::*;
use std::f64::consts::PI;

pub const K_N: f64 = 2000.0;
pub const GAMMA: f64 = 2.5;
pub const R: f64 = 0.5;

/// Collision time of the linear spring-dashpot (docs/physics.md §1.9), computed here
/// independently of the engine.
pub fn t_c(k: f64, gamma: f64, m_eff: f64) -> f64 {
    PI / (k / m_eff - (gamma / (2.0 * m_eff)).powi(2)).sqrt()
}

/// Analytic normal restitution coefficient.
pub fn e_n(k: f64, gamma: f64, m_eff: f64) -> f64 {
    (-gamma * t_c(k, gamma, m_eff) / (2.0 * m_eff)).exp()
}

/// t_c of two unit-mass particles with the study's k_n and γ_n (0.049712).
pub fn tc_pair() -> f64 {
    t_c(K_N, GAMMA, 0.5)
}

/// The default step of §5: t_c/50 = 9.9424e-4.
pub fn dt50() -> f64 {
    tc_pair() / 50.0
}

/// The study's material with the given friction coefficients.
pub fn study(mu_s: f64, mu_r: f64, mu_t: f64) -> ContactParams {
    ContactParams::study(K_N, GAMMA, mu_s, mu_r, mu_t)
}

/// Mass of a sphere of radius r with ρ_p = 6/π.
pub fn mass(r: f64) -> f64 {
    8.0 * r * r * r
}

/// A floor at z = 0 (particles live above it).
pub fn floor() -> FlatWall {
    FlatWall::new(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), 0)
}

/// Builds a simulation with one species, panicking on set-up errors.
pub fn sim(cfg: SimConfig, p: Particles, par: ContactParams, walls: Vec<FlatWall>) -> Simulation {
    Simulation::new(cfg, p, SpeciesTable::uniform(1, par), walls).expect("valid set-up")
}

/// Index of the particle with id `id` (particles may be re-sorted).
pub fn idx(sim: &Simulation, id: u32) -> usize {
    sim.index_of(id).expect("particle id exists")
}

/// Number of active contacts.
pub fn contacts(sim: &Simulation) -> usize {
    let mut n = 0;
    sim.for_each_contact(|_| n += 1);
    n
}

/// The first active contact, if any.
pub fn first_contact(sim: &Simulation) -> Option<ContactView> {
    let mut out = None;
    sim.for_each_contact(|c| {
        if out.is_none() {
            out = Some(c);
        }
    });
    out
}

/// Least-squares slope of y against x.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Relative deviation |got − want| / |want|.
pub fn rel(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// SplitMix64: a tiny deterministic generator for test set-ups.
pub use granum_rng::SplitMix64 as Rng;

/// Random vectors from the test generator.
pub trait RandomVec {
    /// A vector with components uniform in [−a, a), drawn x, y, z.
    fn vec(&mut self, a: f64) -> DVec3;
}

impl RandomVec for Rng {
    fn vec(&mut self, a: f64) -> DVec3 {
        DVec3::new(self.range(-a, a), self.range(-a, a), self.range(-a, a))
    }
}

/// The study's radius range (docs/physics.md §3.2).
pub const R_MIN: f64 = 0.440559;
pub const R_MAX: f64 = 0.555070;

/// What a single head-on collision looked like.
#[derive(Debug, Clone)]
pub struct Collision {
    /// Normal relative velocity before (< 0, approach) and after.
    pub vn_before: f64,
    pub vn_after: f64,
    /// Steps after which a contact was active.
    pub steps_in_contact: usize,
    /// Contact duration: start and end located by linear interpolation of the
    /// signed overlap between the last step without and the first step with a
    /// contact (and vice versa).
    pub duration: f64,
    /// Largest sampled overlap and its time, refined by a parabola through the
    /// three samples around the maximum.
    pub delta_peak: f64,
    pub t_peak: f64,
    /// Time at which the overlap became positive.
    pub t_start: f64,
    /// (time, E_kin + E_rot + E_el) at every step with an active contact.
    pub energy: Vec<(f64, f64)>,
}

impl Collision {
    pub fn restitution(&self) -> f64 {
        -self.vn_after / self.vn_before
    }
}

/// Time where a linear interpolant between (t0, y0) and (t1, y1) crosses zero.
pub fn zero_crossing(t0: f64, y0: f64, t1: f64, y1: f64) -> f64 {
    t0 + (t1 - t0) * y0 / (y0 - y1)
}

/// Steps `sim` until the single contact that forms has ended; `vn` gives the
/// normal relative velocity, `overlap` the signed overlap (> 0 in contact).
/// Panics if no contact ends within `max_steps`.
pub fn collide(
    sim: &mut Simulation,
    vn: impl Fn(&Simulation) -> f64,
    overlap: impl Fn(&Simulation) -> f64,
    max_steps: usize,
) -> Collision {
    sim.prepare().unwrap();
    assert_eq!(contacts(sim), 0, "bodies must start apart or just touching");
    let vn_before = vn(sim);
    let mut deltas: Vec<(f64, f64)> = Vec::new();
    let mut energy = Vec::new();
    let mut prev = (sim.time(), overlap(sim));
    let mut t_start = f64::NAN;
    for _ in 0..max_steps {
        sim.step().unwrap();
        let d = sim.diagnostics();
        let now = (sim.time(), overlap(sim));
        if d.contacts > 0 {
            assert!(now.1 > 0.0 && (now.1 - d.max_overlap).abs() < 1e-12);
            if deltas.is_empty() {
                t_start = zero_crossing(prev.0, prev.1, now.0, now.1);
            }
            deltas.push(now);
            energy.push((sim.time(), d.e_kin_trans + d.e_kin_rot + d.e_el()));
        } else if !deltas.is_empty() {
            let t_end = zero_crossing(prev.0, prev.1, now.0, now.1);
            let k = deltas
                .iter()
                .enumerate()
                .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
                .unwrap()
                .0;
            let (mut t_peak, mut delta_peak) = deltas[k];
            if k > 0 && k + 1 < deltas.len() {
                let (y0, y1, y2) = (deltas[k - 1].1, deltas[k].1, deltas[k + 1].1);
                let s = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
                t_peak += s * sim.dt();
                delta_peak = y1 - 0.25 * (y0 - y2) * s;
            }
            return Collision {
                vn_before,
                vn_after: vn(sim),
                steps_in_contact: deltas.len(),
                duration: t_end - t_start,
                delta_peak,
                t_peak,
                t_start,
                energy,
            };
        }
        prev = now;
    }
    panic!("the contact did not end within {max_steps} steps");
}

/// Normal relative velocity (v_P − v_I)·n of particles with ids `p` and `i`.
pub fn pair_vn(sim: &Simulation, p: u32, i: u32) -> f64 {
    let (a, b) = (idx(sim, p), idx(sim, i));
    let ps = sim.particles();
    let n = (ps.pos[a] - ps.pos[b]).normalize();
    (ps.vel[a] - ps.vel[b]).dot(n)
}

/// Signed overlap R_P + R_I − |x_P − x_I| of particles with ids `p` and `i`.
pub fn pair_overlap(sim: &Simulation, p: u32, i: u32) -> f64 {
    let (a, b) = (idx(sim, p), idx(sim, i));
    let ps = sim.particles();
    ps.radius[a] + ps.radius[b] - (ps.pos[a] - ps.pos[b]).length()
}

/// A unit sphere (r = 0.5, m = 1, id 0) resting on the floor at its
/// equilibrium overlap under gravity `g`, with velocity `v` and spin `w`.
pub fn on_floor(par: ContactParams, g: DVec3, v: DVec3, w: DVec3) -> Simulation {
    let mut p = Particles::new();
    let delta = -g.z / par.k_n;
    let a = p.add_with_mass(DVec3::new(0.0, 0.0, R - delta), R, 1.0, 0, Kind::Free);
    p.vel[a] = v;
    p.omega[a] = w;
    let mut cfg = SimConfig::new(dt50(), Domain::open());
    cfg.gravity = g;
    sim(cfg, p, par, vec![floor()])
}

/// One sample of a sphere on the floor.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub v: DVec3,
    pub w: DVec3,
    /// Velocity of the sphere's material at the contact point, v + ω × l_P.
    pub slip: DVec3,
    pub x: DVec3,
}

/// Steps a single-sphere simulation `n` times, sampling after each step.
pub fn record(sim: &mut Simulation, n: usize) -> Vec<Sample> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        sim.step().unwrap();
        let p = sim.particles();
        let mut slip = p.vel[0];
        sim.for_each_contact(|c| {
            slip = p.vel[0] + p.omega[0].cross(c.contact_point - p.pos[0]);
        });
        out.push(Sample {
            t: sim.time(),
            v: p.vel[0],
            w: p.omega[0],
            slip,
            x: p.pos[0],
        });
    }
    out
}

/// Least-squares slope of `f(sample)` over samples with t in [t0, t1].
pub fn rate(s: &[Sample], t0: f64, t1: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    let w: Vec<&Sample> = s.iter().filter(|x| x.t >= t0 && x.t <= t1).collect();
    let t: Vec<f64> = w.iter().map(|x| x.t).collect();
    let y: Vec<f64> = w.iter().map(|x| f(x)).collect();
    slope(&t, &y)
}

/// Mean of `f(sample)` over samples with t in [t0, t1].
pub fn mean(s: &[Sample], t0: f64, t1: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    let y: Vec<f64> = s.iter().filter(|x| x.t >= t0 && x.t <= t1).map(f).collect();
    y.iter().sum::<f64>() / y.len() as f64
}

/// Largest |f(sample)| over samples with t in [t0, t1].
pub fn max_abs(s: &[Sample], t0: f64, t1: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    s.iter()
        .filter(|x| x.t >= t0 && x.t <= t1)
        .map(|x| f(x).abs())
        .fold(0.0, f64::max)
}

/// Gravity of magnitude 1 tilted by `deg` degrees from −z towards +x
/// (a floor inclined by that angle, seen in its own frame).
pub fn tilted_gravity(deg: f64) -> DVec3 {
    let th = deg.to_radians();
    DVec3::new(th.sin(), 0.0, -th.cos())
}

/// Bit patterns of a vector, for exact comparisons (−0 ≠ +0, NaN == NaN).
pub fn bits(v: DVec3) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// Bit patterns of a set of springs.
pub fn history_bits(h: &History) -> [[u64; 3]; 3] {
    [bits(h.sliding), bits(h.rolling), bits(h.torsion)]
}

/// Per particle id: bit patterns of position, velocity, ω, force and torque.
pub fn particle_bits(sim: &Simulation) -> Vec<(u32, [[u64; 3]; 5])> {
    let p = sim.particles();
    let mut out: Vec<(u32, [[u64; 3]; 5])> = (0..p.len())
        .map(|k| {
            (
                p.id[k],
                [
                    bits(p.pos[k]),
                    bits(p.vel[k]),
                    bits(p.omega[k]),
                    bits(p.force[k]),
                    bits(p.torque[k]),
                ],
            )
        })
        .collect();
    out.sort_by_key(|e| e.0);
    out
}

/// Every spring keyed by ids (pairs, then walls), as bit patterns.
pub fn spring_bits(sim: &Simulation) -> Vec<(u8, u32, u32, [[u64; 3]; 3])> {
    let st = sim.state();
    st.pair_history
        .iter()
        .map(|(a, b, h)| (0u8, *a, *b, history_bits(h)))
        .chain(
            st.wall_history
                .iter()
                .map(|(a, w, h)| (1u8, *a, *w, history_bits(h))),
        )
        .collect()
}
