//! The bytes of what ranks send each other: whole particles (every field,
//! exact bits), contact springs keyed by ids, and the short per-step
//! records. Little-endian; a reader that runs out of bytes panics, as a
//! short message is a bug, not an input error.

use granum_dem::{DVec3, History, Kind, Particles};

/// Appends values to a byte buffer.
#[derive(Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }
    /// A u8.
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    /// A u32.
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// A u64.
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// An f64, by its bits.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// A vector.
    pub fn vec3(&mut self, v: DVec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    /// A string.
    pub fn str(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.0.extend_from_slice(s.as_bytes());
    }
    /// The three springs of a contact.
    pub fn history(&mut self, h: &History) {
        self.vec3(h.sliding);
        self.vec3(h.rolling);
        self.vec3(h.torsion);
    }
    /// Particle k of `p`, every field.
    pub fn particle(&mut self, p: &Particles, k: usize) {
        self.u32(p.id[k]);
        for v in [p.pos[k], p.vel[k], p.omega[k], p.force[k], p.torque[k]] {
            self.vec3(v);
        }
        for v in [p.radius[k], p.mass[k], p.inv_mass[k], p.inv_inertia[k]] {
            self.f64(v);
        }
        self.0.extend_from_slice(&p.species[k].to_le_bytes());
        self.u8(p.kind[k] as u8);
    }
    /// A keyed contact: two ids (or an id and a wall) and the springs.
    pub fn contact(&mut self, c: &(u32, u32, History)) {
        self.u32(c.0);
        self.u32(c.1);
        self.history(&c.2);
    }
}

/// Reads values back in the order written.
pub struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// Reads `b` from its start.
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }
    /// Whether every byte was read.
    pub fn done(&self) -> bool {
        self.at == self.b.len()
    }
    fn take(&mut self, n: usize) -> &'a [u8] {
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        s
    }
    /// A u8.
    pub fn u8(&mut self) -> u8 {
        self.take(1)[0]
    }
    /// A u32.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().expect("4 bytes"))
    }
    /// A u64.
    pub fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take(8).try_into().expect("8 bytes"))
    }
    /// An f64.
    pub fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    /// A vector.
    pub fn vec3(&mut self) -> DVec3 {
        DVec3::new(self.f64(), self.f64(), self.f64())
    }
    /// A string.
    pub fn str(&mut self) -> String {
        let n = self.u32() as usize;
        String::from_utf8_lossy(self.take(n)).into_owned()
    }
    /// The three springs of a contact.
    pub fn history(&mut self) -> History {
        History {
            sliding: self.vec3(),
            rolling: self.vec3(),
            torsion: self.vec3(),
        }
    }
    /// A particle, appended to `p`.
    pub fn particle(&mut self, p: &mut Particles) {
        p.id.push(self.u32());
        p.pos.push(self.vec3());
        p.vel.push(self.vec3());
        p.omega.push(self.vec3());
        p.force.push(self.vec3());
        p.torque.push(self.vec3());
        p.radius.push(self.f64());
        p.mass.push(self.f64());
        p.inv_mass.push(self.f64());
        p.inv_inertia.push(self.f64());
        p.species.push(u16::from_le_bytes(
            self.take(2).try_into().expect("2 bytes"),
        ));
        p.kind.push(if self.u8() == 0 {
            Kind::Free
        } else {
            Kind::Fixed
        });
    }
    /// A keyed contact.
    pub fn contact(&mut self) -> (u32, u32, History) {
        (self.u32(), self.u32(), self.history())
    }
}

/// Appends particle k of `from` to `to`, every field.
pub fn copy_particle(from: &Particles, k: usize, to: &mut Particles) {
    to.id.push(from.id[k]);
    to.pos.push(from.pos[k]);
    to.vel.push(from.vel[k]);
    to.omega.push(from.omega[k]);
    to.force.push(from.force[k]);
    to.torque.push(from.torque[k]);
    to.radius.push(from.radius[k]);
    to.mass.push(from.mass[k]);
    to.inv_mass.push(from.inv_mass[k]);
    to.inv_inertia.push(from.inv_inertia[k]);
    to.species.push(from.species[k]);
    to.kind.push(from.kind[k]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_and_its_springs_come_back_with_every_bit() {
        let mut p = Particles::new();
        p.add_with_mass(DVec3::new(0.1, -2.5, 1e-300), 0.5, 0.3, 2, Kind::Free);
        p.add_with_mass(DVec3::new(3.0, 4.0, 5.0), 0.45, 0.2, 1, Kind::Fixed);
        p.vel[0] = DVec3::new(f64::MIN_POSITIVE, -0.0, 1.0 / 3.0);
        p.omega[1] = DVec3::new(7.0, 8.0, 9.0);
        let h = History {
            sliding: DVec3::new(1e-17, 2.0, -3.0),
            rolling: DVec3::splat(0.1),
            torsion: DVec3::new(0.0, 0.0, -0.7),
        };
        let mut w = Writer::new();
        w.particle(&p, 1);
        w.particle(&p, 0);
        w.contact(&(4, 9, h));
        w.str("rank 3: overlap");
        let mut r = Reader::new(&w.0);
        let mut q = Particles::new();
        r.particle(&mut q);
        r.particle(&mut q);
        assert_eq!(r.contact(), (4, 9, h));
        assert_eq!(r.str(), "rank 3: overlap");
        assert!(r.done());
        let mut back = Particles::new();
        copy_particle(&p, 1, &mut back);
        copy_particle(&p, 0, &mut back);
        assert_eq!(q, back);
        assert_eq!(q.vel[1].y.to_bits(), (-0.0f64).to_bits());
        assert_eq!(q.kind, vec![Kind::Fixed, Kind::Free]);
    }
}
