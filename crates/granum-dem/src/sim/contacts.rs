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
    /// Particle indices in the order of their ids (repeated ids, possible in
    /// a hand-built set, in index order): the order in which sums over
    /// particles give the same bits however the particles are stored. A
    /// counting sort (a comparison sort where the ids are sparse).
    pub fn order_by_id(&self) -> Vec<u32> {
        let ids = &self.particles.id;
        let n = ids.len();
        let max = ids.iter().copied().max().unwrap_or(0) as usize;
        if max > 4 * n + 1024 {
            let mut v: Vec<u32> = (0..n as u32).collect();
            v.sort_by_key(|&k| ids[k as usize]);
            return v;
        }
        // counting sort by id (stable)
        let mut start = vec![0u32; max + 2];
        for &id in ids {
            start[id as usize + 1] += 1;
        }
        for k in 0..=max {
            start[k + 1] += start[k];
        }
        let mut v = vec![0u32; n];
        for (k, &id) in ids.iter().enumerate() {
            v[start[id as usize] as usize] = k as u32;
            start[id as usize] += 1;
        }
        v
    }

    /// The slots of the listed pairs whose P is in `order`, run by run
    /// (with `order` from [`Self::order_by_id`]: by the id of P and then of I, an
    /// order that depends neither on how the particles are stored nor on how
    /// the list was built).
    pub(super) fn slots_in<'a>(&'a self, order: &'a [u32]) -> impl Iterator<Item = usize> + 'a {
        let ps = &self.p_start;
        order
            .iter()
            .flat_map(move |&a| ps[a as usize] as usize..ps[a as usize + 1] as usize)
    }

    /// Calls `f` for every active contact: particle pairs by the id of P,
    /// then of I; then wall contacts by the id of the particle, then the wall.
    ///
    /// The pairs' couples are those of the last force pass of the last
    /// [`Self::run`] call (or of [`Self::prepare`]); after a `run` that
    /// returned an error before its last step they may be older than the
    /// forces and torques shown beside them.
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactView)) {
        let img = self.cfg.domain.image();
        let order = self.order_by_id();
        for k in self.slots_in(&order) {
            if self.touching[k] {
                f(self.pair_view(k, &img));
            }
        }
        self.wall_contacts(&order, f);
    }

    /// `f` of every active contact, in the order of
    /// [`Self::for_each_contact`]. With several threads the pairs' views and
    /// `f` are computed in parallel, over runs of particles in id order
    /// (concatenated in order: the same values, in the same order, whatever
    /// the thread count).
    pub fn map_contacts<T: Send>(&self, f: impl Fn(ContactView) -> T + Sync) -> Vec<T> {
        /// Particles (in id order) per parallel work item.
        const RUN: usize = 1024;
        let img = self.cfg.domain.image();
        let order = self.order_by_id();
        let pairs_of = |run: &[u32]| -> Vec<T> {
            self.slots_in(run)
                .filter(|&k| self.touching[k])
                .map(|k| f(self.pair_view(k, &img)))
                .collect()
        };
        let mut out: Vec<T> = match self.pool.as_deref() {
            Some(pool) if order.len() > RUN => {
                use rayon::prelude::*;
                let runs: Vec<Vec<T>> =
                    pool.install(|| order.par_chunks(RUN).map(pairs_of).collect());
                let mut out = Vec::with_capacity(runs.iter().map(Vec::len).sum());
                for r in runs {
                    out.extend(r);
                }
                out
            }
            _ => pairs_of(&order),
        };
        self.wall_contacts(&order, |c| out.push(f(c)));
        out
    }

    /// The view of the contact in slot `k` (a touching pair).
    #[inline]
    fn pair_view(&self, k: usize, img: &crate::domain::MinImage) -> ContactView {
        let p = &self.particles;
        let [a, b] = self.pairs[k];
        let (a, b) = (a as usize, b as usize);
        let [pp, pi] = self.place[k];
        let (o, oi) = (&self.gath[pp as usize], &self.gath[pi as usize]);
        let branch = img.apply(p.pos[a] - p.pos[b]);
        let r = branch.length();
        let n = branch / r;
        let delta = p.radius[a] + p.radius[b] - r;
        ContactView {
            p: a,
            partner: ContactPartner::Particle(b),
            force_on_p: o.f,
            couple_on_p: self.couple.get(k).copied().unwrap_or(DVec3::ZERO),
            torque_on_p: o.t,
            torque_on_i: oi.t,
            normal: n,
            branch,
            contact_point: p.pos[a] - (p.radius[a] - 0.5 * delta) * n,
            delta,
            history: self.springs.get(k),
        }
    }

    /// Calls `f` for every active wall contact, by the position of its
    /// particle in `order`, then by wall.
    fn wall_contacts(&self, order: &[u32], mut f: impl FnMut(ContactView)) {
        let p = &self.particles;
        let nw = self.walls.len();
        for (a, w) in order
            .iter()
            .flat_map(|&a| (0..nw).map(move |w| (a as usize, w)))
        {
            let s = &self.wall_slots[self.wall_slot_index(a, w)];
            if !s.touching {
                continue;
            }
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
