//! Neighbour search: linked cells feeding a Verlet list with a skin.
//!
//! Pairs are listed when their surface gap is below the skin,
//! `|x_a − x_b| < R_a + R_b + skin` (minimum image on periodic axes), so the
//! test is polydisperse-safe. The list stays valid until some particle has
//! moved more than half the skin since the last build. Cells are at least
//! `2 R_max + skin` wide; on periodic axes the cell count divides the period,
//! on open axes the grid covers the particles' bounding box. Pairs of two
//! fixed particles are never listed.

use crate::domain::Domain;
use crate::particles::{Kind, Particles};
use glam::DVec3;

/// Cell grid for one build.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    pub origin: DVec3,
    pub size: DVec3,
    pub n: [usize; 3],
    pub periodic: [bool; 3],
}

impl CellGrid {
    /// A grid with cells at least `min_cell` wide covering `pos`.
    pub fn new(pos: &[DVec3], domain: &Domain, min_cell: f64) -> Self {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        // non-finite positions (a blown-up particle, reported by the step's
        // check) must not make the grid infinite; they land in edge cells
        let mut any = false;
        for x in pos.iter().filter(|x| x.is_finite()) {
            lo = lo.min(*x);
            hi = hi.max(*x);
            any = true;
        }
        if !any {
            lo = DVec3::ZERO;
            hi = DVec3::ZERO;
        }
        let mut cell = min_cell.max(1e-12);
        // cap the number of cells at a few per particle (escaped particles
        // must not blow the grid up)
        let cap = 4 * pos.len().max(1) + 64;
        loop {
            let mut grid = CellGrid {
                periodic: domain.periodic,
                ..Default::default()
            };
            let mut total = 1usize;
            for k in 0..3 {
                if domain.periodic[k] {
                    let len = domain.hi[k] - domain.lo[k];
                    let n = ((len / cell).floor() as usize).max(1);
                    grid.origin[k] = domain.lo[k];
                    grid.size[k] = len / n as f64;
                    grid.n[k] = n;
                } else {
                    let len = (hi[k] - lo[k]).max(0.0);
                    let n = ((len / cell).floor() as usize).saturating_add(1);
                    grid.origin[k] = lo[k];
                    grid.size[k] = cell;
                    grid.n[k] = n;
                }
                total = total.saturating_mul(grid.n[k]);
            }
            if total <= cap {
                return grid;
            }
            cell *= 1.5;
        }
    }

    /// Total number of cells.
    pub fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell coordinates of a position (clamped into the grid).
    #[inline]
    pub fn coords(&self, x: DVec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - self.origin[k]) / self.size[k]).floor();
            c[k] = if f <= 0.0 {
                0
            } else {
                (f as usize).min(self.n[k] - 1)
            };
        }
        c
    }

    /// Linear cell index (x fastest).
    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// The distinct neighbour coordinates (offsets −1, 0, +1) along axis k.
    fn axis_neighbours(&self, k: usize, c: usize) -> ([usize; 3], usize) {
        let n = self.n[k];
        let mut out = [0usize; 3];
        let mut m = 0;
        for off in [-1i64, 0, 1] {
            let v = c as i64 + off;
            let v = if self.periodic[k] {
                v.rem_euclid(n as i64)
            } else if v < 0 || v >= n as i64 {
                continue;
            } else {
                v
            };
            let v = v as usize;
            if !out[..m].contains(&v) {
                out[m] = v;
                m += 1;
            }
        }
        (out, m)
    }
}

/// A Verlet list of candidate pairs, `p` having the lower particle id.
#[derive(Debug, Clone, Default)]
pub struct NeighborList {
    pub skin: f64,
    /// Candidate pairs (particle indices), P first.
    pub pairs: Vec<[u32; 2]>,
    /// Positions at the last build.
    x_ref: Vec<DVec3>,
    /// Number of builds so far.
    pub builds: u64,
    /// Cell order of the particles at the last build (new index -> old index).
    cell_order: Vec<usize>,
}

impl NeighborList {
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
    }

    /// True when some particle moved more than half the skin since the last build
    /// (or the particle count changed).
    pub fn needs_rebuild(&self, pos: &[DVec3], domain: &Domain) -> bool {
        if self.x_ref.len() != pos.len() {
            return true;
        }
        let img = domain.image();
        let lim = 0.25 * self.skin * self.skin;
        pos.iter()
            .zip(&self.x_ref)
            .any(|(x, r)| img.apply(*x - *r).length_squared() > lim)
    }

    /// Permutation that orders particles by cell (new index -> old index).
    pub fn cell_order(p: &Particles, domain: &Domain, skin: f64) -> Vec<usize> {
        let grid = CellGrid::new(&p.pos, domain, 2.0 * p.max_radius() + skin);
        let mut keyed: Vec<(usize, usize)> = p
            .pos
            .iter()
            .enumerate()
            .map(|(k, x)| (grid.index(grid.coords(*x)), k))
            .collect();
        keyed.sort_unstable();
        keyed.into_iter().map(|(_, k)| k).collect()
    }

    /// Rebuilds the candidate pair list from scratch.
    pub fn build(&mut self, p: &Particles, domain: &Domain) {
        let n = p.len();
        let grid = CellGrid::new(&p.pos, domain, 2.0 * p.max_radius() + self.skin);
        let ncell = grid.len();
        // counting sort of particles into cells
        let cell_of: Vec<usize> = p.pos.iter().map(|x| grid.index(grid.coords(*x))).collect();
        let mut start = vec![0u32; ncell + 1];
        for &c in &cell_of {
            start[c + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; n];
        for (k, &c) in cell_of.iter().enumerate() {
            members[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
        self.cell_order.clear();
        self.cell_order.extend(members.iter().map(|&m| m as usize));

        let img = domain.image();
        self.pairs.clear();
        let skin = self.skin;
        for cz in 0..grid.n[2] {
            let (nz, mz) = grid.axis_neighbours(2, cz);
            for cy in 0..grid.n[1] {
                let (ny, my) = grid.axis_neighbours(1, cy);
                for cx in 0..grid.n[0] {
                    let (nx, mx) = grid.axis_neighbours(0, cx);
                    let c = grid.index([cx, cy, cz]);
                    let own = &members[start[c] as usize..start[c + 1] as usize];
                    if own.is_empty() {
                        continue;
                    }
                    for &oz in &nz[..mz] {
                        for &oy in &ny[..my] {
                            for &ox in &nx[..mx] {
                                let d = grid.index([ox, oy, oz]);
                                let other = &members[start[d] as usize..start[d + 1] as usize];
                                for &a in own {
                                    let a = a as usize;
                                    let xa = p.pos[a];
                                    let ra = p.radius[a];
                                    let fa = p.kind[a] == Kind::Fixed;
                                    for &b in other {
                                        let b = b as usize;
                                        if b <= a || (fa && p.kind[b] == Kind::Fixed) {
                                            continue;
                                        }
                                        let cut = ra + p.radius[b] + skin;
                                        let dx = img.apply(xa - p.pos[b]);
                                        if dx.length_squared() < cut * cut {
                                            let (pp, ii) =
                                                if p.id[a] < p.id[b] { (a, b) } else { (b, a) };
                                            self.pairs.push([pp as u32, ii as u32]);
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        self.x_ref.clear();
        self.x_ref.extend_from_slice(&p.pos);
        self.builds += 1;
    }

    /// Forgets the reference positions, forcing a rebuild at the next check.
    pub fn invalidate(&mut self) {
        self.x_ref.clear();
    }
}
