//! Energies and contact statistics of a simulation (docs/physics.md §1.10).
//!
//! Elastic energy E_el = Σ_contacts ½k_n δ² + ½k_s|ξ_s|² + ½k_r|ξ_r|² + ½k_t|ξ_o|²;
//! the drivers' kinetic energy is translational only, free particles only.
//! The time-step check lives in [`crate::timestep`] (re-exported here).

use crate::particles::Kind;
use crate::sim::{ContactPartner, ContactView, Simulation};
pub use crate::timestep::{
    collision_time, mode_time, restitution, step_limit, ModeTime, StepLimit,
};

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
        self.diagnostics_with(false)
    }

    /// [`Self::diagnostics`]; `sort_keys` sums the contacts after sorting
    /// their keys even where the visit is in key order already (tests: both
    /// give the same bits).
    fn diagnostics_with(&self, sort_keys: bool) -> Diagnostics {
        let p = self.particles();
        let mut d = Diagnostics {
            time: self.time(),
            step: self.step_count(),
            ..Default::default()
        };
        let mut order: Vec<usize> = (0..p.len()).filter(|&k| p.kind[k] == Kind::Free).collect();
        order.sort_unstable_by_key(|&k| p.id[k]);
        for &k in &order {
            d.e_kin_trans += 0.5 * p.mass[k] * p.vel[k].length_squared();
            d.e_kin_rot += 0.5 * p.inertia(k) * p.omega[k].length_squared();
        }
        let species = self.species();
        let walls = self.walls();
        // each contact's key (id of P, then id of I or u32::MAX − wall) and
        // energy terms; the sums run in the order of the keys
        let term = |c: &ContactView| -> (u64, [f64; 4], f64) {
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
            let e = [
                0.5 * par.k_n * c.delta * c.delta,
                0.5 * par.k_s * c.history.sliding.length_squared(),
                0.5 * par.k_r * c.history.rolling.length_squared(),
                0.5 * par.k_t * c.history.torsion.length_squared(),
            ];
            (key, e, rmin)
        };
        let add = |d: &mut Diagnostics, e: [f64; 4]| {
            d.e_el_normal += e[0];
            d.e_el_sliding += e[1];
            d.e_el_rolling += e[2];
            d.e_el_torsion += e[3];
        };
        let count = |d: &mut Diagnostics, c: &ContactView, rmin: f64| {
            d.contacts += 1;
            d.max_overlap = d.max_overlap.max(c.delta);
            d.max_overlap_ratio = d.max_overlap_ratio.max(c.delta / rmin);
        };
        if self.ids_unique() && !sort_keys {
            // visited in key order already (distinct ids, distinct keys)
            self.for_each_contact_by_particle(|c| {
                let (_, e, rmin) = term(&c);
                count(&mut d, &c, rmin);
                add(&mut d, e);
            });
        } else {
            let mut terms: Vec<(u64, [f64; 4])> = Vec::new();
            self.for_each_contact(|c| {
                let (key, e, rmin) = term(&c);
                count(&mut d, &c, rmin);
                terms.push((key, e));
            });
            terms.sort_unstable_by_key(|t| t.0);
            for (_, e) in &terms {
                add(&mut d, *e);
            }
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

#[cfg(test)]
mod tests {
    use crate::*;

    /// A hundred spheres settling on a floor between two side walls:
    /// pair and wall contacts, loaded springs.
    fn settling() -> Simulation {
        let mut p = Particles::new();
        let mut id = 0u32;
        for i in 0..5 {
            for j in 0..5 {
                for k in 0..4 {
                    let x = DVec3::new(1.0 * i as f64, 1.0 * j as f64, 0.5 + 0.99 * k as f64)
                        + 0.01 * DVec3::new((id % 3) as f64, (id % 5) as f64, (id % 7) as f64);
                    let a = p.add_with_mass(x, 0.5 - 0.01 * (id % 4) as f64, 1.0, 0, Kind::Free);
                    p.omega[a] = DVec3::new(0.1 * (id % 3) as f64, -0.2, 0.05 * (id % 5) as f64);
                    id += 1;
                }
            }
        }
        let walls = vec![
            FlatWall::new(DVec3::ZERO, -DVec3::Z, 0),
            FlatWall::new(DVec3::new(-0.5, 0.0, 0.0), -DVec3::X, 0),
            FlatWall::new(DVec3::new(4.5, 0.0, 0.0), DVec3::X, 0),
        ];
        let mut cfg = SimConfig::new(0.005, Domain::open());
        cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
        let par = ContactParams::study(2000.0, 2.5, 0.5, 0.5, 0.5);
        let mut s = Simulation::new(cfg, p, SpeciesTable::uniform(1, par), walls).unwrap();
        s.run(1500).unwrap();
        s
    }

    #[test]
    fn contact_sums_in_visit_order_equal_the_sorted_sums() {
        let s = settling();
        let (a, b) = (s.diagnostics(), s.diagnostics_with(true));
        let mut walls = 0;
        s.for_each_contact(|c| walls += matches!(c.partner, ContactPartner::Wall(_)) as usize);
        assert!(
            walls > 10 && a.contacts > walls + 20,
            "{} contacts, {walls} with walls",
            a.contacts
        );
        assert!(a.e_el_sliding > 0.0 && a.e_el_rolling > 0.0 && a.e_el_torsion > 0.0);
        let bits = |d: &Diagnostics| {
            [
                d.e_el_normal,
                d.e_el_sliding,
                d.e_el_rolling,
                d.e_el_torsion,
                d.max_overlap,
            ]
            .map(f64::to_bits)
        };
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.contacts, b.contacts);
    }
}
