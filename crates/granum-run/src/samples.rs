//! The bridge from engine contacts to coarse-graining samples.
//!
//! Free particles only; every physical contact once; boundary contacts
//! (with a fixed particle or a wall) oriented with the free particle as P
//! (CONTACT_TO_P, docs/physics.md §4.3): when the engine's P is the fixed particle,
//! the force, couple and normal are reversed and the segment runs from the
//! contact point to the free particle. Fixed–fixed pairs never occur.

use crate::engine::CellView;
use granum_cg::{CgContact, CgParticle, ContactKind};
use granum_dem::{ContactPartner, Kind};

/// Reusable buffers for one sample (no allocation once warmed up).
///
/// Particles are listed in id order and contacts in the order of their
/// (particle id, partner id) keys, whatever the engine's internal (spatially
/// sorted) order is: the coarse-grained sums are then bit-identical between
/// a run and the same run resumed from a checkpoint.
#[derive(Debug, Default, Clone)]
pub struct SampleBuffers {
    /// The particles, in id order.
    pub particles: Vec<CgParticle>,
    /// The contacts, in (particle id, partner id) order.
    pub contacts: Vec<CgContact>,
    keys: Vec<(u64, u32)>,
    scratch_p: Vec<CgParticle>,
    scratch_c: Vec<CgContact>,
}

fn reorder<T: Copy>(v: &mut Vec<T>, keys: &mut [(u64, u32)], scratch: &mut Vec<T>) {
    keys.sort_unstable();
    scratch.clear();
    scratch.extend(keys.iter().map(|&(_, k)| v[k as usize]));
    std::mem::swap(v, scratch);
}

impl SampleBuffers {
    /// Fills the buffers from the simulation's current state.
    pub fn fill(&mut self, sim: &impl CellView) {
        let p = sim.view_particles();
        self.particles.clear();
        self.contacts.clear();
        self.keys.clear();
        for k in 0..p.len() {
            if p.kind[k] == Kind::Free {
                self.keys
                    .push((p.id[k] as u64, self.particles.len() as u32));
                self.particles.push(CgParticle {
                    pos: p.pos[k].to_array(),
                    vel: p.vel[k].to_array(),
                    mass: p.mass[k],
                    torque: p.torque[k].to_array(),
                });
            }
        }
        reorder(&mut self.particles, &mut self.keys, &mut self.scratch_p);
        self.keys.clear();
        let keys = &mut self.keys;
        let contacts = &mut self.contacts;
        sim.view_contacts(&mut |c| {
            let key = match c.partner {
                ContactPartner::Particle(i) => ((p.id[c.p] as u64) << 32) | p.id[i] as u64,
                ContactPartner::Wall(w) => {
                    ((p.id[c.p] as u64) << 32) | (u32::MAX - w as u32) as u64
                }
            };
            let before = contacts.len();
            let p_free = p.kind[c.p] == Kind::Free;
            match c.partner {
                ContactPartner::Particle(i) => {
                    let i_free = p.kind[i] == Kind::Free;
                    if p_free && i_free {
                        contacts.push(CgContact {
                            force_on_p: c.force_on_p.to_array(),
                            couple_on_p: c.couple_on_p.to_array(),
                            x_p: p.pos[c.p].to_array(),
                            branch: c.branch.to_array(),
                            contact_point: c.contact_point.to_array(),
                            normal: c.normal.to_array(),
                            kind: ContactKind::IToP,
                        });
                    } else if p_free {
                        let x = p.pos[c.p];
                        contacts.push(CgContact {
                            force_on_p: c.force_on_p.to_array(),
                            couple_on_p: c.couple_on_p.to_array(),
                            x_p: x.to_array(),
                            branch: (x - c.contact_point).to_array(),
                            contact_point: c.contact_point.to_array(),
                            normal: c.normal.to_array(),
                            kind: ContactKind::ContactToP,
                        });
                    } else if i_free {
                        // the engine's P is fixed: make the free particle P. The
                        // segment x_free − c = −(R_I − δ/2) n is taken from the
                        // normal (periodic-safe: x_I and c may lie on opposite
                        // sides of the periodic boundary).
                        let x = p.pos[i];
                        let beta = -(p.radius[i] - 0.5 * c.delta) * c.normal;
                        contacts.push(CgContact {
                            force_on_p: (-c.force_on_p).to_array(),
                            couple_on_p: (-c.couple_on_p).to_array(),
                            x_p: x.to_array(),
                            branch: beta.to_array(),
                            contact_point: (x - beta).to_array(),
                            normal: (-c.normal).to_array(),
                            kind: ContactKind::ContactToP,
                        });
                    }
                }
                ContactPartner::Wall(_) => {
                    let x = p.pos[c.p];
                    contacts.push(CgContact {
                        force_on_p: c.force_on_p.to_array(),
                        couple_on_p: c.couple_on_p.to_array(),
                        x_p: x.to_array(),
                        branch: (x - c.contact_point).to_array(),
                        contact_point: c.contact_point.to_array(),
                        normal: c.normal.to_array(),
                        kind: ContactKind::ContactToP,
                    });
                }
            }
            if contacts.len() > before {
                keys.push((key, before as u32));
            }
        });
        reorder(&mut self.contacts, &mut self.keys, &mut self.scratch_c);
    }
}
