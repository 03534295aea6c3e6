//! Small vector helpers and the simulation box with its minimum image.

/// `a − b`.
#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + b`.
#[inline]
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `s a`.
#[inline]
pub(crate) fn scale(s: f64, a: [f64; 3]) -> [f64; 3] {
    [s * a[0], s * a[1], s * a[2]]
}

/// `a · b`.
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|a|`.
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The simulation box: a parallelepiped spanned by
/// a = (lx, 0, 0), b = (xy, ly, 0), c = (xz, yz, lz) from `lo`
/// (LAMMPS's restricted triclinic convention; `tilt = [0, 0, 0]` is an
/// orthogonal box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimBox {
    /// Lower corner (xlo, ylo, zlo).
    pub lo: [f64; 3],
    /// Upper corner of the untilted box (xhi, yhi, zhi).
    pub hi: [f64; 3],
    /// Tilt factors [xy, xz, yz].
    pub tilt: [f64; 3],
    /// Periodic directions.
    pub periodic: [bool; 3],
}

impl Default for SimBox {
    fn default() -> Self {
        SimBox {
            lo: [0.0; 3],
            hi: [0.0; 3],
            tilt: [0.0; 3],
            periodic: [false; 3],
        }
    }
}

impl SimBox {
    /// Edge lengths (lx, ly, lz).
    pub fn lengths(&self) -> [f64; 3] {
        sub(self.hi, self.lo)
    }

    /// The minimum image of a separation `d`: periodic images are removed
    /// along c, then b, then a, so tilted periodic boxes are handled
    /// (exact for separations shorter than half the box's heights).
    pub fn min_image(&self, mut d: [f64; 3]) -> [f64; 3] {
        let [lx, ly, lz] = self.lengths();
        let [xy, xz, yz] = self.tilt;
        if self.periodic[2] && lz > 0.0 {
            let k = (d[2] / lz).round();
            if k != 0.0 {
                d[0] -= k * xz;
                d[1] -= k * yz;
                d[2] -= k * lz;
            }
        }
        if self.periodic[1] && ly > 0.0 {
            let k = (d[1] / ly).round();
            if k != 0.0 {
                d[0] -= k * xy;
                d[1] -= k * ly;
            }
        }
        if self.periodic[0] && lx > 0.0 {
            let k = (d[0] / lx).round();
            if k != 0.0 {
                d[0] -= k * lx;
            }
        }
        d
    }

    /// Cartesian position of box-scaled (fractional) coordinates.
    pub fn unscale(&self, s: [f64; 3]) -> [f64; 3] {
        let [lx, ly, lz] = self.lengths();
        let [xy, xz, yz] = self.tilt;
        [
            self.lo[0] + s[0] * lx + s[1] * xy + s[2] * xz,
            self.lo[1] + s[1] * ly + s[2] * yz,
            self.lo[2] + s[2] * lz,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_orthogonal_and_tilted() {
        let b = SimBox {
            lo: [0.0; 3],
            hi: [10.0, 20.0, 30.0],
            tilt: [0.0; 3],
            periodic: [true, true, false],
        };
        assert_eq!(b.min_image([9.0, -19.0, 29.0]), [-1.0, 1.0, 29.0]);
        // tilted: b = (4, 20, 0); a separation of (4.5, 19.5, 0) is the image
        // of (0.5, -0.5, 0)
        let t = SimBox {
            tilt: [4.0, 0.0, 0.0],
            ..b
        };
        let d = t.min_image([4.5, 19.5, 0.0]);
        assert!(
            (d[0] - 0.5).abs() < 1e-12 && (d[1] + 0.5).abs() < 1e-12,
            "{d:?}"
        );
        assert_eq!(t.unscale([0.5, 0.5, 0.0]), [7.0, 10.0, 0.0]);
    }

    #[test]
    fn vector_helpers() {
        assert_eq!(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert_eq!(norm([3.0, 4.0, 0.0]), 5.0);
        assert_eq!(add(scale(2.0, [1.0, 2.0, 3.0]), [1.0; 3]), [3.0, 5.0, 7.0]);
    }
}
