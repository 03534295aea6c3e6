//! The full check of the state after a step: a non-finite free particle or
//! an overlap beyond its limit stops the run with an error that names the
//! bodies. The force pass only raises a flag when one of these may be
//! present; this check then runs to find and report it.

use super::contacts::ContactPartner;
use super::store::Simulation;
use crate::error::DemError;
use crate::particles::Kind;

impl Simulation {
    /// The full check of the state after a step: a non-finite free particle,
    /// then the contact with the largest overlap beyond its limit.
    pub(super) fn check(&self) -> Result<(), DemError> {
        let p = &self.particles;
        let suggested = self.step_limit.max_stable_dt();
        for k in 0..p.len() {
            if p.kind[k] == Kind::Free
                && !(p.pos[k].is_finite() && p.vel[k].is_finite() && p.omega[k].is_finite())
            {
                return Err(DemError::NonFinite {
                    step: self.step,
                    id: p.id[k],
                    pos: p.pos[k].to_array(),
                    vel: p.vel[k].to_array(),
                    suggested_dt: suggested,
                });
            }
        }
        let cfg = &self.cfg;
        let mut worst: Option<(f64, f64, usize, ContactPartner)> = None;
        let mut consider = |ratio: f64, limit: f64, a: usize, b: ContactPartner| {
            if ratio > limit && worst.as_ref().is_none_or(|w| ratio > w.0) {
                worst = Some((ratio, limit, a, b));
            }
        };
        let img = cfg.domain.image();
        let order = self.order_by_id();
        for k in self.slots_in(&order) {
            if self.touching[k] {
                let [a, b] = self.pairs[k];
                let (a, b) = (a as usize, b as usize);
                let both_free = p.kind[a] == Kind::Free && p.kind[b] == Kind::Free;
                let limit = if both_free {
                    cfg.max_overlap_fraction
                } else {
                    cfg.max_overlap_fraction_fixed
                };
                // the overlap of the last evaluation (same arithmetic as the kernel)
                let r = img.apply(p.pos[a] - p.pos[b]).length();
                let delta = p.radius[a] + p.radius[b] - r;
                consider(
                    delta / p.radius[a].min(p.radius[b]),
                    limit,
                    a,
                    ContactPartner::Particle(b),
                );
            }
        }
        let nw = self.walls.len();
        for k in 0..self.particles.len() * nw {
            let s = &self.wall_slots[self.wall_slot_index(k / nw, k % nw)];
            if s.touching {
                let a = k / nw;
                consider(
                    s.delta / p.radius[a],
                    cfg.max_overlap_fraction_fixed,
                    a,
                    ContactPartner::Wall(k % nw),
                );
            }
        }
        let worst = worst.and_then(|(r, limit, a, b)| {
            let mut found = None;
            self.for_each_contact(|c| {
                if c.p == a && c.partner == b {
                    found = Some((r, limit, c));
                }
            });
            found
        });
        if let Some((_, limit, c)) = worst {
            let (b, pos_b) = match c.partner {
                ContactPartner::Particle(i) => {
                    (format!("particle id {}", p.id[i]), p.pos[i].to_array())
                }
                ContactPartner::Wall(w) => (format!("wall {w}"), c.contact_point.to_array()),
            };
            return Err(DemError::ExcessiveOverlap {
                step: self.step,
                a: format!("particle id {}", p.id[c.p]),
                b,
                overlap: c.delta,
                limit,
                pos_a: p.pos[c.p].to_array(),
                pos_b,
                suggested_dt: suggested,
            });
        }
        Ok(())
    }
}
