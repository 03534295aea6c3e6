//! Particle storage: a struct of arrays in f64.
//!
//! A particle is either *free* (integrated) or *fixed* (not integrated; moves
//! with its constant prescribed velocity, ω = 0). Fixed particles have
//! `inv_mass = inv_inertia = 0` but keep their real radius and mass.
//! Ids are stable across spatial re-sorting.

use glam::DVec3;

/// Free or fixed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// Integrated by the equations of motion.
    Free = 0,
    /// Moves with a prescribed constant velocity; never integrated.
    Fixed = 1,
}

/// All particles, struct of arrays. Index `k` of every vector is one particle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    /// Particle ids, unchanged by spatial re-sorting.
    pub id: Vec<u32>,
    /// Positions.
    pub pos: Vec<DVec3>,
    /// Velocities (the prescribed ones for fixed particles).
    pub vel: Vec<DVec3>,
    /// Angular velocities (zero for fixed particles).
    pub omega: Vec<DVec3>,
    /// Forces of the last evaluation.
    pub force: Vec<DVec3>,
    /// Torques of the last evaluation.
    pub torque: Vec<DVec3>,
    /// Radii.
    pub radius: Vec<f64>,
    /// Masses (the real ones, for fixed particles too).
    pub mass: Vec<f64>,
    /// 1/m for free particles, 0 for fixed ones.
    pub inv_mass: Vec<f64>,
    /// 1/I for free particles, 0 for fixed ones.
    pub inv_inertia: Vec<f64>,
    /// Species indices into the [`SpeciesTable`](crate::SpeciesTable).
    pub species: Vec<u16>,
    /// Free or fixed.
    pub kind: Vec<Kind>,
}

impl Particles {
    /// No particles.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Next unused id (ids are assigned in creation order).
    pub fn next_id(&self) -> u32 {
        self.id.iter().max().map_or(0, |m| m + 1)
    }

    /// Adds a solid sphere of the given density; returns its index.
    /// Moment of inertia I = (2/5) m r².
    pub fn add_sphere(
        &mut self,
        pos: DVec3,
        radius: f64,
        density: f64,
        species: u16,
        kind: Kind,
    ) -> usize {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.add_with_mass(pos, radius, mass, species, kind)
    }

    /// Adds a sphere with an explicit mass; returns its index.
    pub fn add_with_mass(
        &mut self,
        pos: DVec3,
        radius: f64,
        mass: f64,
        species: u16,
        kind: Kind,
    ) -> usize {
        let id = self.next_id_fast();
        self.add_with_id(id, pos, radius, mass, species, kind)
    }

    /// Adds a sphere with an explicit id and mass (a saved state read back:
    /// its ids need not be in creation order); returns its index. The caller
    /// keeps the ids unique.
    pub fn add_with_id(
        &mut self,
        id: u32,
        pos: DVec3,
        radius: f64,
        mass: f64,
        species: u16,
        kind: Kind,
    ) -> usize {
        self.id.push(id);
        self.pos.push(pos);
        self.vel.push(DVec3::ZERO);
        self.omega.push(DVec3::ZERO);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.radius.push(radius);
        self.mass.push(mass);
        self.species.push(species);
        self.kind.push(kind);
        self.inv_mass.push(0.0);
        self.inv_inertia.push(0.0);
        let k = self.len() - 1;
        self.set_kind(k, kind);
        k
    }

    fn next_id_fast(&self) -> u32 {
        // ids are created in increasing order unless particles were removed and
        // re-sorted; fall back to a scan only then.
        match self.id.last() {
            None => 0,
            Some(&last) if self.is_id_sorted_tail(last) => last + 1,
            Some(_) => self.next_id(),
        }
    }

    fn is_id_sorted_tail(&self, last: u32) -> bool {
        // cheap check: last id is the maximum when the vector is in creation order
        self.id.len() as u64 <= last as u64 + 1 && self.id.first().is_none_or(|&f| f <= last)
    }

    /// Moment of inertia of particle k (solid sphere).
    pub fn inertia(&self, k: usize) -> f64 {
        0.4 * self.mass[k] * self.radius[k] * self.radius[k]
    }

    /// Makes particle k free or fixed. Fixing zeroes v and ω.
    pub fn set_kind(&mut self, k: usize, kind: Kind) {
        self.kind[k] = kind;
        match kind {
            Kind::Free => {
                self.inv_mass[k] = 1.0 / self.mass[k];
                self.inv_inertia[k] = 1.0 / self.inertia(k);
            }
            Kind::Fixed => {
                self.inv_mass[k] = 0.0;
                self.inv_inertia[k] = 0.0;
                self.vel[k] = DVec3::ZERO;
                self.omega[k] = DVec3::ZERO;
            }
        }
    }

    /// Keeps only the particles for which `keep(k)` is true, preserving order and ids.
    pub fn retain(&mut self, mut keep: impl FnMut(usize) -> bool) {
        let mask: Vec<bool> = (0..self.len()).map(&mut keep).collect();
        macro_rules! filt {
            ($($f:ident),*) => {$(
                let mut it = mask.iter();
                self.$f.retain(|_| *it.next().unwrap());
            )*};
        }
        filt!(
            id,
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            inv_mass,
            inv_inertia,
            species,
            kind
        );
    }

    /// Applies the permutation `order` (new index -> old index) to every array.
    pub fn permute(&mut self, order: &[usize]) {
        self.permute_par(order, None);
    }

    /// [`Self::permute`], the arrays permuted side by side in `pool`.
    pub fn permute_par(&mut self, order: &[usize], pool: Option<&rayon::ThreadPool>) {
        let Particles {
            id,
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            inv_mass,
            inv_inertia,
            species,
            kind,
        } = self;
        // two halves of about the same bytes
        let mut first = || {
            gather(pos, order);
            gather(vel, order);
            gather(omega, order);
            gather(id, order);
            gather(species, order);
            gather(kind, order);
        };
        let mut second = || {
            gather(force, order);
            gather(torque, order);
            gather(radius, order);
            gather(mass, order);
            gather(inv_mass, order);
            gather(inv_inertia, order);
        };
        match pool {
            Some(pool) => {
                pool.join(&mut first, &mut second);
            }
            None => {
                first();
                second();
            }
        }
    }

    /// Number of free particles.
    pub fn n_free(&self) -> usize {
        self.kind.iter().filter(|&&k| k == Kind::Free).count()
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
}

/// `v[k] = v_old[order[k]]` for every k.
fn gather<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
    let new: Vec<T> = order.iter().map(|&o| v[o]).collect();
    *v = new;
}
