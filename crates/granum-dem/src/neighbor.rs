//! Neighbour search: linked cells feeding a Verlet list with a skin.
//!
//! Pairs are listed when their surface gap is below the skin,
//! `|x_a − x_b| < R_a + R_b + skin` (minimum image on periodic axes), so the
//! test is polydisperse-safe. The list stays valid as long as no two
//! particles together have moved the skin since the last build, so the
//! simulation's drift (`sim/integrate.rs`) asks for a rebuild when the two
//! largest displacements since the last build add up to the skin; a
//! per-particle half-skin test during the drift only decides when those two
//! are looked up (docs/physics.md §2.1). Cells are at least `2 R_max + skin`
//! wide; on periodic axes the cell count divides the period, on open axes the
//! grid covers the particles' bounding box. Pairs of two fixed particles are
//! never listed.

use crate::domain::Domain;
use crate::law::lanes::{Lanes, Mask, Period};
use crate::particles::{Kind, Particles};
use glam::DVec3;

/// Cell grid for one build.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    /// Lower corner of cell (0, 0, 0).
    pub origin: DVec3,
    /// Cell edge length per axis.
    pub size: DVec3,
    /// Number of cells per axis.
    pub n: [usize; 3],
    /// Periodic axes (those of the domain).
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

    /// True when the grid has no cells.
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

    /// The distinct cells around the cell at coordinates `cc` (offsets −1,
    /// 0, +1 per axis, wrapped on periodic axes; the cell itself included),
    /// z slowest, and how many there are.
    #[inline(always)]
    fn neighbour_cells(&self, cc: [usize; 3]) -> ([usize; 27], usize) {
        let (zs, mz) = self.axis_neighbours(2, cc[2]);
        let (ys, my) = self.axis_neighbours(1, cc[1]);
        let (xs, mx) = self.axis_neighbours(0, cc[0]);
        let mut out = [0usize; 27];
        let mut m = 0;
        for &oz in &zs[..mz] {
            for &oy in &ys[..my] {
                for &ox in &xs[..mx] {
                    out[m] = self.index([ox, oy, oz]);
                    m += 1;
                }
            }
        }
        (out, m)
    }

    /// The distinct neighbour coordinates (offsets −1, 0, +1) along axis k.
    #[inline(always)]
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

/// Which code lists the pairs (all list the same pairs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Search {
    /// Runs of consecutive indices for particles in cell order, in the
    /// widest lanes this CPU has.
    Fastest,
    /// The same with portable lanes.
    Portable,
    /// The general cell loop, whatever the particle order.
    General,
}

/// What the pair search of one build needs.
struct Cells<'a> {
    grid: &'a CellGrid,
    start: &'a [u32],
    members: &'a [u32],
    in_cell_order: bool,
    pos: &'a [DVec3],
    radius: &'a [f64],
    kind: &'a [Kind],
    id: &'a [u32],
    img: crate::domain::MinImage,
    skin: f64,
    /// The positions' coordinates and the radii as four arrays, each
    /// [`PAD`] elements longer than the particles (filled for particles in
    /// cell order: the runs of [`Self::run_pairs`] read them in sequence, a
    /// lane group at a time, past a run's end).
    xyzr: [&'a [f64]; 4],
    /// Pairs are wanted only where their lower index is below this (a
    /// distributed rank: its own particles come first, and a pair of two
    /// of its ghosts is not listed); the general loop skips the others.
    lead: usize,
}

/// Elements past the last particle in each array of [`Cells::xyzr`]: a lane
/// group that starts at a run's last candidate reads them (its lanes past
/// the run are masked off).
const PAD: usize = 4;

/// Lanes from `v[j..j + 4]`.
///
/// # Safety
/// `j + 4 <= v.len()` (`v` is padded by [`PAD`] and `j` is a particle's
/// index).
#[inline(always)]
unsafe fn group<L: Lanes<4>>(v: &[f64], j: usize) -> L {
    debug_assert!(j + 4 <= v.len());
    // SAFETY: four elements from j are in `v` (the caller's promise)
    L::from_array(unsafe { v.as_ptr().add(j).cast::<[f64; 4]>().read_unaligned() })
}

impl Cells<'_> {
    /// [`Self::pairs`] compiled for AVX2 (wider distance tests); the same
    /// pairs in the same order.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn pairs_avx2(&self, c0: usize, c1: usize, out: &mut Vec<[u32; 2]>) {
        self.pairs_body::<crate::law::lanes::Avx2>(c0, c1, out);
    }

    /// The pairs of cells `c0..c1` with the widest distance tests this CPU
    /// runs (see [`Self::pairs_body`]), or portable lanes along
    /// [`Search::Portable`].
    fn pairs(&self, path: Search, c0: usize, c1: usize, out: &mut Vec<[u32; 2]>) {
        #[cfg(target_arch = "x86_64")]
        if path != Search::Portable && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2
            return unsafe { self.pairs_avx2(c0, c1, out) };
        }
        self.pairs_body::<crate::law::lanes::Portable>(c0, c1, out);
    }

    /// Appends the pairs of cells `c0..c1` (linear index, x fastest) to `out`,
    /// cell by cell. Within a cell the order depends on the path (inner
    /// cells of sorted particles go by rows); nothing downstream depends on
    /// it: the simulation sorts its slots by P and the id of I, and visits
    /// contacts by id. `L`: the lanes of the distance tests of particles in
    /// cell order (their cells' members are runs of indices).
    #[inline(always)]
    fn pairs_body<L: Lanes<4>>(&self, c0: usize, c1: usize, out: &mut Vec<[u32; 2]>) {
        let (grid, start) = (self.grid, self.start);
        let [nx, ny, nz] = grid.n;
        // Cells one away from every face of the grid have their 27 neighbours
        // at fixed offsets, in the loop's order (z, then y, then x, each −1,
        // 0, +1) and without wrapping or repeats (the general loop's inner
        // cells; particles in cell order take the runs below).
        let mut offsets = [0isize; 27];
        let mut n_off = 0;
        for dz in -1isize..=1 {
            for dy in -1isize..=1 {
                for dx in -1isize..=1 {
                    offsets[n_off] = (dz * ny as isize + dy) * nx as isize + dx;
                    n_off += 1;
                }
            }
        }
        let inner = |c: usize, n: usize| c >= 1 && c + 1 < n;
        // Around an inner cell no difference needs the minimum image when
        // each periodic axis has at least 5 cells: the particles of inner
        // cells are not clamped into them, so their differences are below
        // two cells, under half the period. With particles in cell order the
        // members of a cell are a run of indices.
        let straight = self.in_cell_order && (0..3).all(|k| !grid.periodic[k] || grid.n[k] >= 5);
        // the minimum image of the differences in run_pairs (with WRAP)
        let per = Period::axes(&self.img);
        let (mut cx, mut cy, mut cz) = (c0 % nx, (c0 / nx) % ny, c0 / (nx * ny));
        for c in c0..c1 {
            if start[c] != start[c + 1] {
                let inside = inner(cx, nx) && inner(cy, ny) && inner(cz, nz);
                if inside && straight {
                    self.cell_rows::<L>(&per, c, nx, nx * ny, out);
                } else if self.in_cell_order {
                    self.cell_runs::<L>(&per, c, [cx, cy, cz], out);
                } else if inside {
                    // each pair of cells once, from the lower one: the cell
                    // itself, then its 13 later neighbours (the positive
                    // offsets, after the cell's own at 13)
                    self.cell_self(c, out);
                    for &off in &offsets[14..] {
                        self.cell_cross(c, (c as isize + off) as usize, out);
                    }
                } else {
                    // the distinct neighbours, each pair of cells once
                    // (the relation is symmetric)
                    let (cells, m) = grid.neighbour_cells([cx, cy, cz]);
                    for &d in &cells[..m] {
                        if d == c {
                            self.cell_self(c, out);
                        } else if d > c {
                            self.cell_cross(c, d, out);
                        }
                    }
                }
            }
            cx += 1;
            if cx == nx {
                cx = 0;
                cy += 1;
                if cy == ny {
                    cy = 0;
                    cz += 1;
                }
            }
        }
    }

    /// The pairs of the particles of inner cell `c` with the particles after
    /// them in the 14 cells from c on (the rest of c and the next cell, then
    /// three cells of the next row and nine of the next layer): for particles
    /// stored in cell order these are five runs of consecutive indices, and
    /// around an inner cell no difference needs the minimum image.
    #[inline(always)]
    fn cell_rows<L: Lanes<4>>(
        &self,
        per: &[Period; 3],
        c: usize,
        nx: usize,
        nxy: usize,
        out: &mut Vec<[u32; 2]>,
    ) {
        let start = self.start;
        let (pos, radius, kind) = (self.pos, self.radius, self.kind);
        let row = |d: usize| start[d - 1] as usize..start[d + 2] as usize;
        let rows = [
            row(c + nx),
            row(c + nxy - nx),
            row(c + nxy),
            row(c + nxy + nx),
        ];
        let own_end = start[c + 2] as usize;
        for a in start[c] as usize..start[c + 1] as usize {
            let (xa, ra, fa) = (pos[a], radius[a], kind[a] == Kind::Fixed);
            self.run_pairs::<L, false>(per, a, xa, ra, fa, a + 1..own_end, out);
            for r in &rows {
                self.run_pairs::<L, false>(per, a, xa, ra, fa, r.clone(), out);
            }
        }
    }

    /// The pairs of the particles of cell `c` (at coordinates `cc`) with the
    /// particles after them in its distinct neighbour cells from c on, for
    /// particles in cell order (the cells before c hold only lower indices):
    /// each cell's particles are a run of indices, tested with the minimum
    /// image. For the cells [`Self::cell_rows`] does not take: those at a
    /// face of the grid, and all when a periodic axis has fewer than 5 cells.
    #[inline(always)]
    fn cell_runs<L: Lanes<4>>(
        &self,
        per: &[Period; 3],
        c: usize,
        cc: [usize; 3],
        out: &mut Vec<[u32; 2]>,
    ) {
        let start = self.start;
        let (cells, m) = self.grid.neighbour_cells(cc);
        let mut runs = [(0usize, 0usize); 27];
        let mut nr = 0;
        for &d in &cells[..m] {
            if d > c && start[d] != start[d + 1] {
                runs[nr] = (start[d] as usize, start[d + 1] as usize);
                nr += 1;
            }
        }
        let (pos, radius, kind) = (self.pos, self.radius, self.kind);
        let own_end = start[c + 1] as usize;
        for a in start[c] as usize..own_end {
            let (xa, ra, fa) = (pos[a], radius[a], kind[a] == Kind::Fixed);
            self.run_pairs::<L, true>(per, a, xa, ra, fa, a + 1..own_end, out);
            for &(lo, hi) in &runs[..nr] {
                self.run_pairs::<L, true>(per, a, xa, ra, fa, lo..hi, out);
            }
        }
    }

    /// Appends the pairs of particle `a` with the particles `run` (all after
    /// it; with `WRAP` the differences take the minimum image, else they need
    /// none): the tests of [`Self::pair_loop`], four candidates at a time in
    /// lanes (the same operations per lane: the same pairs), the lanes past
    /// the run's end masked off, then the pairs of the hits.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn run_pairs<L: Lanes<4>, const WRAP: bool>(
        &self,
        per: &[Period; 3],
        a: usize,
        xa: DVec3,
        ra: f64,
        fa: bool,
        run: std::ops::Range<usize>,
        out: &mut Vec<[u32; 2]>,
    ) {
        let (kind, id) = (self.kind, self.id);
        let [xs, ys, zs, rs] = self.xyzr;
        let (x4, y4, z4) = (L::splat(xa.x), L::splat(xa.y), L::splat(xa.z));
        let (r4, s4) = (L::splat(ra), L::splat(self.skin));
        let ida = id[a];
        debug_assert!(run.end <= xs.len() - PAD);
        let mut j = run.start;
        while j < run.end {
            // the same operations as `(xa - x_b).length_squared()` and
            // `ra + r_b + skin`
            // SAFETY: j is a particle's index (below run.end), and the
            // arrays hold PAD elements more than the particles
            let (bx, by, bz, br) = unsafe {
                (
                    group::<L>(xs, j),
                    group::<L>(ys, j),
                    group::<L>(zs, j),
                    group::<L>(rs, j),
                )
            };
            let (mut dx, mut dy, mut dz) = (x4 - bx, y4 - by, z4 - bz);
            if WRAP {
                // `MinImage::apply`, lane by lane
                dx = per[0].wrap(dx);
                dy = per[1].wrap(dy);
                dz = per[2].wrap(dz);
            }
            let cut = r4 + br + s4;
            let left = run.end - j;
            let valid = if left >= 4 { 0b1111 } else { (1 << left) - 1 };
            let mut bits = (dx * dx + dy * dy + dz * dz).lt(cut * cut).bits() & valid;
            while bits != 0 {
                let b = j + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if fa && kind[b] == Kind::Fixed {
                    continue;
                }
                out.push(if ida < id[b] {
                    [a as u32, b as u32]
                } else {
                    [b as u32, a as u32]
                });
            }
            j += 4;
        }
    }

    /// Appends the pairs within cell `c` (each once: the higher index of
    /// the two is the partner), in the order of its particles.
    #[inline(always)]
    fn cell_self(&self, c: usize, out: &mut Vec<[u32; 2]>) {
        let all = self.members_of(c);
        // a cell's members ascend: those from `lead` on pair only with
        // higher indices, none of which is wanted
        let own = &all[..all.partition_point(|&a| (a as usize) < self.lead)];
        self.pair_loop::<true>(own, all, out);
    }

    /// Appends the pairs between cell `c` and another cell `d` (each pair
    /// of cells visited once: every pair of their particles is a
    /// candidate), but none of two particles from `lead` on.
    #[inline(always)]
    fn cell_cross(&self, c: usize, d: usize, out: &mut Vec<[u32; 2]>) {
        let (cs, ds) = (self.members_of(c), self.members_of(d));
        let split = |v: &[u32]| v.partition_point(|&a| (a as usize) < self.lead);
        let (kc, kd) = (split(cs), split(ds));
        self.pair_loop::<false>(&cs[..kc], ds, out);
        self.pair_loop::<false>(&cs[kc..], &ds[..kd], out);
    }

    /// The particles of cell `c`, ascending.
    #[inline(always)]
    fn members_of(&self, c: usize) -> &[u32] {
        &self.members[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Appends the pairs (a of `own`, b of `other`) within the list's cutoff,
    /// not both fixed, and with `ORDERED` only those with b > a.
    #[inline(always)]
    fn pair_loop<const ORDERED: bool>(&self, own: &[u32], other: &[u32], out: &mut Vec<[u32; 2]>) {
        // larger cell pairs take the branchy loop (few of their candidates hit)
        const BRANCH_FREE_MAX: usize = 256;
        let (pos, radius, kind, id) = (self.pos, self.radius, self.kind, self.id);
        let (img, skin) = (self.img, self.skin);
        if other.is_empty() || own.is_empty() {
            return;
        }
        if own.len() * other.len() > BRANCH_FREE_MAX {
            for &a in own {
                let a = a as usize;
                let xa = pos[a];
                let ra = radius[a];
                let fa = kind[a] == Kind::Fixed;
                for &b in other {
                    let b = b as usize;
                    if (ORDERED && b <= a) || (fa && kind[b] == Kind::Fixed) {
                        continue;
                    }
                    let cut = ra + radius[b] + skin;
                    let dx = img.apply(xa - pos[b]);
                    if dx.length_squared() < cut * cut {
                        let (pp, ii) = if id[a] < id[b] { (a, b) } else { (b, a) };
                        out.push([pp as u32, ii as u32]);
                    }
                }
            }
            return;
        }
        // the same tests without data-dependent branches: every candidate is
        // written past the end, the length advances on a hit
        out.reserve(own.len() * other.len());
        let spare = &mut out.spare_capacity_mut()[..own.len() * other.len()];
        let mut len = 0;
        for &a in own {
            let a = a as usize;
            let xa = pos[a];
            let ra = radius[a];
            let fa = kind[a] == Kind::Fixed;
            for &b in other {
                let b = b as usize;
                let cut = ra + radius[b] + skin;
                let dx = img.apply(xa - pos[b]);
                let hit = (!ORDERED | (b > a))
                    & !(fa & (kind[b] == Kind::Fixed))
                    & (dx.length_squared() < cut * cut);
                let (pp, ii) = if id[a] < id[b] { (a, b) } else { (b, a) };
                spare[len].write([pp as u32, ii as u32]);
                len += hit as usize;
            }
        }
        // SAFETY: the first `len` spare elements were written
        unsafe { out.set_len(out.len() + len) };
    }
}

/// Particles binned into the cells of one grid (cells at least
/// `2 R_max + skin` wide): a counting sort by cell, within a cell by index.
#[derive(Debug, Clone, Default)]
pub struct CellBins {
    /// The grid.
    pub grid: CellGrid,
    /// Where each cell's particles start in `members` (one entry per cell,
    /// and the end).
    pub start: Vec<u32>,
    /// Particle indices, cell by cell.
    pub members: Vec<u32>,
    /// Whether the particles are stored in cell order (`members` is 0..n).
    pub in_cell_order: bool,
}

impl CellBins {
    /// The particles at their current positions, binned for a list with
    /// this skin.
    pub fn new(p: &Particles, domain: &Domain, skin: f64) -> Self {
        let n = p.len();
        let grid = CellGrid::new(&p.pos, domain, 2.0 * p.max_radius() + skin);
        let ncell = grid.len();
        let cell_of: Vec<u32> = p
            .pos
            .iter()
            .map(|x| grid.index(grid.coords(*x)) as u32)
            .collect();
        let mut start = vec![0u32; ncell + 1];
        for &c in &cell_of {
            start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; n];
        for (k, &c) in cell_of.iter().enumerate() {
            members[fill[c as usize] as usize] = k as u32;
            fill[c as usize] += 1;
        }
        let in_cell_order = cell_of.windows(2).all(|w| w[0] <= w[1]);
        Self {
            grid,
            start,
            members,
            in_cell_order,
        }
    }

    /// The permutation that puts the particles in cell order (new index ->
    /// old index), for [`Particles::permute`].
    pub fn order(&self) -> Vec<usize> {
        self.members.iter().map(|&k| k as usize).collect()
    }

    /// The same bins for the particles permuted by [`Self::order`]: the
    /// same cells, each holding a run of consecutive indices.
    pub fn sorted(mut self) -> Self {
        for (k, m) in self.members.iter_mut().enumerate() {
            *m = k as u32;
        }
        self.in_cell_order = true;
        self
    }
}

/// A Verlet list of candidate pairs, `p` having the lower particle id.
#[derive(Debug, Clone, Default)]
pub struct NeighborList {
    /// Pairs are listed while their surface gap is below this length.
    pub skin: f64,
    /// Candidate pairs (particle indices), P first.
    pub pairs: Vec<[u32; 2]>,
    /// Positions at the last build.
    x_ref: Vec<DVec3>,
    /// Number of builds so far.
    pub builds: u64,
    /// Per-slab output of the parallel build, kept between builds (worker
    /// threads then reuse their buffers instead of growing their allocators'
    /// pools at every build).
    slabs: Vec<Vec<[u32; 2]>>,
    /// The coordinates and radii of the particles as four padded arrays
    /// (scratch of a build, see [`Cells::xyzr`]).
    xyzr: [Vec<f64>; 4],
}

impl NeighborList {
    /// An empty list with the given skin (filled by [`Self::build`]).
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
    }

    /// Permutation that orders particles by cell (new index -> old index).
    pub fn cell_order(p: &Particles, domain: &Domain, skin: f64) -> Vec<usize> {
        CellBins::new(p, domain, skin).order()
    }

    /// Rebuilds the candidate pair list from scratch.
    pub fn build(&mut self, p: &Particles, domain: &Domain) {
        self.build_par(p, domain, None);
    }

    /// [`Self::build`], over slabs of cells in parallel in `pool`; the list is
    /// the same, in the same order, whatever the pool.
    pub fn build_par(&mut self, p: &Particles, domain: &Domain, pool: Option<&rayon::ThreadPool>) {
        let bins = CellBins::new(p, domain, self.skin);
        self.build_with(p, domain, &bins, pool, Search::Fastest, p.len());
    }

    /// [`Self::build_par`] from particles already binned with this list's
    /// skin, at their current positions (`bins` from [`CellBins::new`], or
    /// [`CellBins::sorted`] after the particles were put in its order).
    pub fn build_binned(
        &mut self,
        p: &Particles,
        domain: &Domain,
        bins: &CellBins,
        pool: Option<&rayon::ThreadPool>,
    ) {
        self.build_with(p, domain, bins, pool, Search::Fastest, p.len());
    }

    /// [`Self::build_binned`] for a distributed rank whose own particles
    /// are the first `lead`: pairs of two later particles (ghosts) may be
    /// left out (the search skips them where the particles are not in cell
    /// order; the caller drops any that remain).
    pub fn build_binned_led(
        &mut self,
        p: &Particles,
        domain: &Domain,
        bins: &CellBins,
        pool: Option<&rayon::ThreadPool>,
        lead: usize,
    ) {
        self.build_with(p, domain, bins, pool, Search::Fastest, lead);
    }

    /// [`Self::build_binned`] along `path` (tests: every path lists the
    /// same pairs).
    fn build_with(
        &mut self,
        p: &Particles,
        domain: &Domain,
        bins: &CellBins,
        pool: Option<&rayon::ThreadPool>,
        path: Search,
        lead: usize,
    ) {
        let n = p.len();
        assert_eq!(bins.members.len(), n, "cell bins of another particle set");
        let grid = &bins.grid;
        let ncell = grid.len();
        // Particles stored in cell order (spatial sorting): a cell before c
        // holds only lower indices, so it contributes no pair (b > a) to c and
        // is skipped; the pairs are the same as without the skip.
        let in_cell_order = path != Search::General && bins.in_cell_order;
        let (start, members) = (&bins.start[..], &bins.members[..]);
        for (k, v) in self.xyzr.iter_mut().enumerate() {
            v.clear();
            if in_cell_order {
                if k < 3 {
                    v.extend(p.pos.iter().map(|x| x[k]));
                } else {
                    v.extend_from_slice(&p.radius);
                }
                v.resize(n + PAD, 0.0);
            }
        }
        let [xs, ys, zs, rs] = &self.xyzr;
        let cells = Cells {
            grid,
            start,
            members,
            in_cell_order,
            pos: &p.pos[..n],
            radius: &p.radius[..n],
            kind: &p.kind[..n],
            id: &p.id[..n],
            img: domain.image(),
            skin: self.skin,
            xyzr: [xs, ys, zs, rs],
            lead: lead.min(n),
        };
        self.pairs.clear();
        let slabs = if pool.is_some() { 16 } else { 1 };
        if let (Some(pool), true) = (pool, slabs > 1 && ncell >= 2 * slabs) {
            use rayon::prelude::*;
            self.slabs.resize_with(slabs, Vec::new);
            // slabs of about equal particle counts (a pour's upper cells are
            // empty); the first cell of slab s is the first whose particles
            // start at or after s / slabs of them
            let first = |s: usize| {
                if s == slabs {
                    ncell
                } else {
                    start[..ncell].partition_point(|&k| (k as usize) * slabs < n * s)
                }
            };
            pool.install(|| {
                self.slabs.par_iter_mut().enumerate().for_each(|(s, v)| {
                    v.clear();
                    cells.pairs(path, first(s), first(s + 1), v);
                })
            });
            self.pairs
                .reserve_exact(self.slabs.iter().map(|v| v.len()).sum());
            for v in &self.slabs {
                self.pairs.extend_from_slice(v);
            }
        } else {
            cells.pairs(path, 0, ncell, &mut self.pairs);
        }
        self.x_ref.clear();
        self.x_ref.extend_from_slice(&p.pos);
        self.builds += 1;
    }

    /// Heap bytes held between builds.
    pub fn memory_bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + self.x_ref.capacity() * std::mem::size_of::<DVec3>()
            + self.slabs.iter().map(|v| v.capacity() * 8).sum::<usize>()
            + self.xyzr.iter().map(|v| v.capacity() * 8).sum::<usize>()
    }

    /// Positions at the last build (empty before the first).
    pub(crate) fn reference_positions(&self) -> &[DVec3] {
        &self.x_ref
    }

    /// Forgets the reference positions, forcing a rebuild at the next check.
    pub fn invalidate(&mut self) {
        self.x_ref.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Particles at random (overlaps allowed), some fixed, in a box periodic
    /// in y, stored in cell order as after the spatial sort.
    fn sorted_cloud(n: usize, ly: f64) -> (Particles, Domain) {
        let mut rng = granum_rng::SplitMix64::new(9);
        let mut p = Particles::new();
        for _ in 0..n {
            let x = DVec3::new(
                rng.range(-8.0, 8.0),
                rng.range(0.0, ly),
                rng.range(0.0, 12.0),
            );
            let kind = if rng.range(0.0, 1.0) < 0.2 {
                Kind::Fixed
            } else {
                Kind::Free
            };
            p.add_with_mass(x, rng.range(0.44, 0.56), 1.0, 0, kind);
        }
        let domain = Domain::new(
            DVec3::new(-20.0, 0.0, -20.0),
            DVec3::new(20.0, ly, 40.0),
            [false, true, false],
        );
        let order = NeighborList::cell_order(&p, &domain, 0.2);
        p.permute(&order);
        (p, domain)
    }

    /// Every candidate pair by brute force: not both fixed, centres closer
    /// than r_a + r_b + skin (minimum image), at least one index below
    /// `lead`; as (lower id, higher id) index pairs, sorted.
    fn brute_force(p: &Particles, domain: &Domain, skin: f64, lead: usize) -> Vec<[u32; 2]> {
        let img = domain.image();
        let mut v = Vec::new();
        for a in 0..p.len() {
            for b in a + 1..p.len() {
                if a >= lead && b >= lead {
                    continue;
                }
                if p.kind[a] == Kind::Fixed && p.kind[b] == Kind::Fixed {
                    continue;
                }
                let cut = p.radius[a] + p.radius[b] + skin;
                if img.apply(p.pos[a] - p.pos[b]).length_squared() < cut * cut {
                    let (pp, ii) = if p.id[a] < p.id[b] { (a, b) } else { (b, a) };
                    v.push([pp as u32, ii as u32]);
                }
            }
        }
        v.sort_unstable();
        v
    }

    #[test]
    fn the_general_loop_lists_the_pairs_of_a_brute_force_search() {
        // particles out of cell order (reversed, then every third moved to
        // the front), all leading and 40 % leading; 5+ cells along the
        // periodic y and 2 (the boundary path, every neighbour distinct)
        for ly in [9.0, 2.7] {
            let (mut p, domain) = sorted_cloud(2500, ly);
            let mut order: Vec<usize> = (0..p.len()).rev().filter(|k| k % 3 == 0).collect();
            order.extend((0..p.len()).rev().filter(|k| k % 3 != 0));
            p.permute(&order);
            let bins = CellBins::new(&p, &domain, 0.2);
            assert!(!bins.in_cell_order);
            for lead in [p.len(), 1000] {
                let mut l = NeighborList::new(0.2);
                l.build_binned_led(&p, &domain, &bins, None, lead);
                let mut got = l.pairs.clone();
                got.sort_unstable();
                let want = brute_force(&p, &domain, 0.2, lead);
                assert!(want.len() > 2000, "{} pairs", want.len());
                assert_eq!(got, want, "ly = {ly}, lead = {lead}");
            }
        }
    }

    #[test]
    fn a_led_build_lists_every_pair_with_a_lead_particle() {
        // particles out of cell order (the general loop), the first 40 %
        // leading: the led build keeps every pair with a leading particle
        // and drops at least the pairs among the others that it skips
        let (mut p, domain) = sorted_cloud(3000, 9.0);
        let order: Vec<usize> = (0..p.len()).rev().collect();
        p.permute(&order);
        let bins = CellBins::new(&p, &domain, 0.2);
        assert!(!bins.in_cell_order);
        let lead = 1200;
        let mut all = NeighborList::new(0.2);
        all.build_binned(&p, &domain, &bins, None);
        let mut led = NeighborList::new(0.2);
        led.build_binned_led(&p, &domain, &bins, None, lead);
        let key = |l: &[[u32; 2]]| {
            let mut v: Vec<[u32; 2]> = l
                .iter()
                .copied()
                .filter(|&[a, b]| (a as usize) < lead || (b as usize) < lead)
                .collect();
            v.sort_unstable();
            v
        };
        assert!(key(&all.pairs).len() > 1000);
        assert_eq!(key(&all.pairs), key(&led.pairs));
        let rest = |l: &[[u32; 2]]| {
            l.iter()
                .filter(|&&[a, b]| (a as usize) >= lead && (b as usize) >= lead)
                .count()
        };
        assert!(rest(&all.pairs) > 1000, "the others have pairs among them");
        assert_eq!(rest(&led.pairs), 0, "none of them is listed");
    }

    #[test]
    fn the_shortcuts_for_sorted_particles_list_the_pairs_of_the_general_loop() {
        // 5+ cells along y (no minimum image around inner cells) and 2
        // (every difference may need it)
        for ly in [9.0, 2.7] {
            let (p, domain) = sorted_cloud(3000, ly);
            let mut fast = NeighborList::new(0.2);
            fast.build(&p, &domain);
            let bins = CellBins::new(&p, &domain, 0.2);
            let along = |path: Search, pool: Option<&rayon::ThreadPool>| {
                let mut l = NeighborList::new(0.2);
                l.build_with(&p, &domain, &bins, pool, path, p.len());
                l.pairs
            };
            let general = along(Search::General, None);
            assert!(fast.pairs.len() > 3000, "{} pairs", fast.pairs.len());
            // the same pairs (the order is free: slots are sorted after the build)
            let set = |l: &[[u32; 2]]| {
                let mut v = l.to_vec();
                v.sort_unstable();
                v
            };
            assert_eq!(set(&fast.pairs), set(&general), "ly = {ly}");
            assert_eq!(fast.pairs.len(), general.len());
            // portable lanes: the same pairs in the same order; and over
            // slabs in a pool, the same order again
            assert_eq!(along(Search::Portable, None), fast.pairs, "ly = {ly}");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(3)
                .build()
                .unwrap();
            assert_eq!(along(Search::Fastest, Some(&pool)), fast.pairs, "ly = {ly}");
            assert_eq!(
                along(Search::Portable, Some(&pool)),
                fast.pairs,
                "ly = {ly}"
            );
            // and every pair is a real candidate: no fixed-fixed, gap below the skin
            let img = domain.image();
            for &[a, b] in &fast.pairs {
                let (a, b) = (a as usize, b as usize);
                assert!(p.id[a] < p.id[b]);
                assert!(!(p.kind[a] == Kind::Fixed && p.kind[b] == Kind::Fixed));
                let gap = img.apply(p.pos[a] - p.pos[b]).length() - p.radius[a] - p.radius[b];
                assert!(gap < 0.2, "gap {gap}");
            }
        }
    }

    #[test]
    fn sorted_bins_are_the_bins_of_the_permuted_particles() {
        let (mut p, domain) = sorted_cloud(2000, 9.0);
        // scramble the cell order, then bin, permute and compare
        let n = p.len();
        let scramble: Vec<usize> = (0..n).map(|k| (k * 7919) % n).collect();
        p.permute(&scramble);
        let bins = CellBins::new(&p, &domain, 0.2);
        assert!(!bins.in_cell_order);
        p.permute(&bins.order());
        let fresh = CellBins::new(&p, &domain, 0.2);
        let sorted = bins.sorted();
        assert!(fresh.in_cell_order && sorted.in_cell_order);
        assert_eq!(fresh.start, sorted.start);
        assert_eq!(fresh.members, sorted.members);
        let ids: Vec<u32> = (0..n as u32).collect();
        assert_eq!(sorted.members, ids);
    }
}
