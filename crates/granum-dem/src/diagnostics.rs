//! Energies and contact statistics of a simulation (docs/physics.md §1.10).
//!
//! Elastic energy E_el = Σ_contacts ½k_n δ² + ½k_s|ξ_s|² + ½k_r|ξ_r|² + ½k_t|ξ_o|²;
//! the drivers' kinetic energy is translational only, free particles only.
//! The time-step check lives in [`crate::timestep`] (re-exported here).

use crate::particles::{Kind, Particles};
use crate::sim::{ContactPartner, ContactView, Simulation};
use crate::species::SpeciesTable;
pub use crate::timestep::{
    collision_time, mode_time, restitution, step_limit, ModeTime, StepLimit,
};
use crate::walls::FlatWall;

/// A snapshot of global quantities.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Diagnostics {
    /// Simulated time.
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Σ ½ m v² over free particles.
    pub e_kin_trans: f64,
    /// Σ ½ I ω² over free particles.
    pub e_kin_rot: f64,
    /// Σ ½ k_n δ² over contacts.
    pub e_el_normal: f64,
    /// Σ ½ k_s |ξ_s|² over contacts.
    pub e_el_sliding: f64,
    /// Σ ½ k_r |ξ_r|² over contacts.
    pub e_el_rolling: f64,
    /// Σ ½ k_t |ξ_o|² over contacts.
    pub e_el_torsion: f64,
    /// Active contacts (pairs + walls).
    pub contacts: usize,
    /// Contacts per free particle, counting each contact once.
    pub contacts_per_particle: f64,
    /// Largest overlap δ.
    pub max_overlap: f64,
    /// Largest δ / (smaller radius).
    pub max_overlap_ratio: f64,
}

impl Diagnostics {
    /// Total elastic energy.
    pub fn e_el(&self) -> f64 {
        self.e_el_normal + self.e_el_sliding + self.e_el_rolling + self.e_el_torsion
    }
}

impl Simulation {
    /// Computes energies and contact statistics of the current state.
    ///
    /// Every sum runs in the order of particle ids (and of contact keys), not
    /// of the engine's spatially sorted storage, so the figures are
    /// bit-identical between a run and the same run resumed from a checkpoint.
    pub fn diagnostics(&self) -> Diagnostics {
        let (p, species, walls) = (self.particles(), self.species(), self.walls());
        // each contact's terms in parallel with several threads; summed in
        // key order by `assemble`
        let terms = self.map_contacts(|c| contact_terms(&c, p, species, walls));
        let order = self.order_by_id();
        Diagnostics::assemble(
            self.time(),
            self.step_count(),
            p,
            order.iter().map(|&k| k as usize),
            terms,
        )
    }
}

/// One contact's part of the [`Diagnostics`]: its sort key (P's id, then
/// I's id; walls after every particle), its four elastic energies, its
/// overlap and its overlap over the smaller radius.
pub fn contact_terms(
    c: &ContactView,
    p: &Particles,
    species: &SpeciesTable,
    walls: &[FlatWall],
) -> ContactTerms {
    let (par, rmin, key) = match c.partner {
        ContactPartner::Particle(i) => (
            species.get(p.species[c.p], p.species[i]),
            p.radius[c.p].min(p.radius[i]),
            ((p.id[c.p] as u64) << 32) | p.id[i] as u64,
        ),
        ContactPartner::Wall(w) => (
            species.get(p.species[c.p], walls[w].species),
            p.radius[c.p],
            ((p.id[c.p] as u64) << 32) | (u32::MAX - w as u32) as u64,
        ),
    };
    (
        key,
        [
            0.5 * par.k_n * c.delta * c.delta,
            0.5 * par.k_s * c.history.sliding.length_squared(),
            0.5 * par.k_r * c.history.rolling.length_squared(),
            0.5 * par.k_t * c.history.torsion.length_squared(),
        ],
        c.delta,
        c.delta / rmin,
    )
}

/// See [`contact_terms`].
pub type ContactTerms = (u64, [f64; 4], f64, f64);

impl Diagnostics {
    /// The diagnostics of particles `p`, visited in id order by `by_id`
    /// (indices into `p`), and of the contacts' `terms` (any order: they
    /// are summed by key). The same bits for the same particles and
    /// contacts, however they are stored or computed.
    pub fn assemble(
        time: f64,
        step: u64,
        p: &Particles,
        by_id: impl Iterator<Item = usize>,
        terms: Vec<ContactTerms>,
    ) -> Diagnostics {
        let mut d = Diagnostics {
            time,
            step,
            ..Default::default()
        };
        for k in by_id.filter(|&k| p.kind[k] == Kind::Free) {
            d.e_kin_trans += 0.5 * p.mass[k] * p.vel[k].length_squared();
            d.e_kin_rot += 0.5 * p.inertia(k) * p.omega[k].length_squared();
        }
        let mut sums: Vec<(u64, [f64; 4])> = terms
            .into_iter()
            .map(|(key, e, delta, ratio)| {
                d.contacts += 1;
                d.max_overlap = d.max_overlap.max(delta);
                d.max_overlap_ratio = d.max_overlap_ratio.max(ratio);
                (key, e)
            })
            .collect();
        sums.sort_unstable_by_key(|t| t.0);
        for (_, e) in &sums {
            d.e_el_normal += e[0];
            d.e_el_sliding += e[1];
            d.e_el_rolling += e[2];
            d.e_el_torsion += e[3];
        }
        let nf = p.n_free();
        d.contacts_per_particle = if nf > 0 {
            d.contacts as f64 / nf as f64
        } else {
            0.0
        };
        d
    }
}
