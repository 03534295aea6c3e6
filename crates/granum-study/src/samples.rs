//! The bridge from engine contacts to coarse-graining samples.
//!
//! Free particles only; every physical contact once; boundary contacts
//! (with a fixed particle or a wall) oriented with the free particle as P
//! (CONTACT_TO_P, physics.md §4.3): when the engine's P is the fixed particle,
//! the force, couple and normal are reversed and the segment runs from the
//! contact point to the free particle. Fixed–fixed pairs never occur.

use granum_cg::{CgContact, CgParticle, ContactKind};
use granum_dem::{ContactPartner, Kind, Simulation};

/// Reusable buffers for one sample (no allocation once warmed up).
#[derive(Debug, Default, Clone)]
pub struct SampleBuffers {
    pub particles: Vec<CgParticle>,
    pub contacts: Vec<CgContact>,
}

impl SampleBuffers {
    /// Fills the buffers from the simulation's current state.
    pub fn fill(&mut self, sim: &Simulation) {
        let p = sim.particles();
        self.particles.clear();
        self.contacts.clear();
        for k in 0..p.len() {
            if p.kind[k] == Kind::Free {
                self.particles.push(CgParticle {
                    pos: p.pos[k].to_array(),
                    vel: p.vel[k].to_array(),
                    mass: p.mass[k],
                    torque: p.torque[k].to_array(),
                });
            }
        }
        sim.for_each_contact(|c| {
            let p_free = p.kind[c.p] == Kind::Free;
            match c.partner {
                ContactPartner::Particle(i) => {
                    let i_free = p.kind[i] == Kind::Free;
                    if p_free && i_free {
                        self.contacts.push(CgContact {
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
                        self.contacts.push(CgContact {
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
                        self.contacts.push(CgContact {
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
                    self.contacts.push(CgContact {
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
        });
    }
}
