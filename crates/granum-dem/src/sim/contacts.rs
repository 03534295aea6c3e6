//! What a step leaves to read per contact: [`ContactView`], built from the
//! contact storage and the current positions by
//! [`Simulation::for_each_contact`].

use super::store::Simulation;
use crate::law::History;
use glam::DVec3;

/// The other body of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactPartner {
    /// A particle (index into `Particles`).
    Particle(usize),
    /// A flat wall (index into the wall list).
    Wall(usize),
}

/// One active contact as seen after a step (positions of that step).
#[derive(Debug, Clone, Copy)]
pub struct ContactView {
    /// Index of P (lower id for particle pairs, the particle for walls).
    pub p: usize,
    /// The other body: particle I or a wall.
    pub partner: ContactPartner,
    /// Force on P: F_n + F_s.
    pub force_on_p: DVec3,
    /// Rolling + torsion couple on P.
    pub couple_on_p: DVec3,
    /// Total torque on P from this contact.
    pub torque_on_p: DVec3,
    /// Total torque on I (zero for walls).
    pub torque_on_i: DVec3,
    /// Unit normal from I to P.
    pub normal: DVec3,
    /// Branch vector x_P − x_I (minimum image); for walls s·n.
    pub branch: DVec3,
    /// Contact point c = x_P − (R_P − δ/2) n.
    pub contact_point: DVec3,
    /// Overlap δ.
    pub delta: f64,
    /// The springs after this step.
    pub history: History,
}

impl Simulation {
    /// Calls `f` for every active contact (pairs in list order, then walls by particle).
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactView)) {
        let p = &self.particles;
        let img = self.cfg.domain.image();
        for &k in &self.view {
            let k = k as usize;
            if !self.touching[k] {
                continue;
            }
            let [a, b] = self.pairs[k];
            let (a, b) = (a as usize, b as usize);
            let o = &self.out[k];
            let branch = img.apply(p.pos[a] - p.pos[b]);
            let r = branch.length();
            let n = branch / r;
            let delta = p.radius[a] + p.radius[b] - r;
            f(ContactView {
                p: a,
                partner: ContactPartner::Particle(b),
                force_on_p: o.f,
                couple_on_p: self.couple.get(k).copied().unwrap_or(DVec3::ZERO),
                torque_on_p: o.tp,
                torque_on_i: o.ti,
                normal: n,
                branch,
                contact_point: p.pos[a] - (p.radius[a] - 0.5 * delta) * n,
                delta,
                history: self.springs.get(k),
            });
        }
        let nw = self.walls.len();
        for k in 0..self.particles.len() * nw {
            let s = &self.wall_slots[self.wall_slot_index(k / nw, k % nw)];
            if !s.touching {
                continue;
            }
            let (a, w) = (k / nw, k % nw);
            let wall = &self.walls[w];
            let sdist = wall.distance(p.pos[a]);
            let n = -wall.outward_normal;
            let delta = p.radius[a] - sdist;
            f(ContactView {
                p: a,
                partner: ContactPartner::Wall(w),
                force_on_p: s.f,
                couple_on_p: s.couple,
                torque_on_p: s.tau,
                torque_on_i: DVec3::ZERO,
                normal: n,
                branch: sdist * n,
                contact_point: p.pos[a] - (p.radius[a] - 0.5 * delta) * n,
                delta,
                history: s.hist,
            });
        }
    }
}
