//! The Verlet-list rebuild: the optional spatial sort, the new list, the
//! contact slots sorted by P then by the id of I, the springs of touching
//! pairs merged over from the previous list, and the gather order (each
//! particle's run of terms, each slot's two places in it).

use super::buffers::{keep_len, refill};
use super::kernel::SideOut;
use super::parallel::{chunk_len, chunks, Shared, PAIR_CHUNK, PARTICLE_CHUNK};
use super::store::Simulation;
use crate::neighbor::CellBins;
use crate::particles::Kind;
use glam::DVec3;

impl Simulation {
    /// Sets `wall_touching` from the wall slots (after they were loaded).
    pub(super) fn sync_wall_touching(&mut self) {
        let nw = self.walls.len();
        let flags = (0..self.particles.len() * nw)
            .map(|k| self.wall_slots[self.wall_slot_index(k / nw, k % nw)].touching)
            .collect();
        self.wall_touching = flags;
    }

    /// Rebuilds the Verlet list (after an optional spatial sort) and carries the
    /// springs of every touching pair over.
    ///
    /// The old slots are kept (swapped into `prev`) and merged
    /// into the new ones: a particle's pairs as P are one run in both lists,
    /// sorted by the id of I, so each new slot takes its springs from the old
    /// run of the same particle in one pass (P is the pair's lower id, so the
    /// same particle is P in both lists). Every new slot is written once, in
    /// parallel over particles. With repeated ids (a hand-built set) the
    /// springs are carried over by id instead, on one thread.
    pub(super) fn rebuild(&mut self) {
        std::mem::swap(&mut self.pairs, &mut self.prev.pairs);
        std::mem::swap(&mut self.touching, &mut self.prev.touching);
        std::mem::swap(&mut self.springs, &mut self.prev.springs);
        std::mem::swap(&mut self.p_start, &mut self.prev.p_start);
        // the ids of the old indices, and the old index of each new one
        let mut old_id = Vec::new();
        let mut perm: Option<Vec<usize>> = None;
        let domain = self.cfg.domain;
        // one binning serves the sort and the build
        let mut bins = CellBins::new(&self.particles, &domain, self.nlist.skin);
        if self.cfg.spatial_sort && !bins.in_cell_order {
            let order = bins.order();
            let nw = self.walls.len();
            if nw > 0 {
                // the slots stay in their rows; their rows and flags move
                self.wall_row = order.iter().map(|&o| self.wall_row[o]).collect();
                let mut wt = Vec::with_capacity(self.wall_touching.len());
                for &o in &order {
                    wt.extend_from_slice(&self.wall_touching[o * nw..(o + 1) * nw]);
                }
                self.wall_touching = wt;
            }
            old_id = self.particles.id.clone();
            self.particles.permute_par(&order, self.pool.as_deref());
            bins = bins.sorted();
            perm = Some(order);
        }
        let lead = self.owned.unwrap_or(self.particles.len());
        self.nlist
            .build_binned_led(&self.particles, &domain, &bins, self.pool.as_deref(), lead);
        drop(bins);
        let p = &self.particles;
        let n = p.len();
        let old_id: &[u32] = if perm.is_some() { &old_id } else { &p.id };
        // the list's own copy is not kept (the slots hold the pairs)
        let mut built = std::mem::take(&mut self.nlist.pairs);
        if let Some(k) = self.owned {
            // a distributed rank needs no pair of two ghosts
            let k = k as u32;
            built.retain(|&[a, b]| a < k || b < k);
        }
        let m = built.len();
        // the places are u32 (the lane kernel writes through them
        // unchecked; the sort keys below hold a slot in 32 bits)
        assert!(
            2 * m <= u32::MAX as usize,
            "{m} candidate pairs: too many for u32 places"
        );
        // slot order: by P index (counting sort), then by the id of I
        let mut p_start = vec![0u32; n + 1];
        for &[a, _] in &built {
            p_start[a as usize + 1] += 1;
        }
        for k in 0..n {
            p_start[k + 1] += p_start[k];
        }
        // each slot's sort key: the id of I above its index in `built`
        let mut order = vec![0u64; m];
        {
            let mut fill = p_start.clone();
            for (t, &[a, b]) in built.iter().enumerate() {
                order[fill[a as usize] as usize] = (u64::from(p.id[b as usize]) << 32) | t as u64;
                fill[a as usize] += 1;
            }
        }
        let pool = self.pool.as_deref();
        let pchunk = chunk_len(n, self.cfg.threads, PARTICLE_CHUNK);
        {
            let so = Shared::new(&mut order);
            let p_start = &p_start;
            chunks(pool, n, pchunk, |lo, hi| {
                // SAFETY: the runs of disjoint particle ranges are disjoint
                let run = unsafe { so.range(p_start[lo] as usize, p_start[hi] as usize) };
                let base = p_start[lo] as usize;
                for k in lo..hi {
                    run[p_start[k] as usize - base..p_start[k + 1] as usize - base].sort_unstable();
                }
                false
            });
        }
        refill(&mut self.pairs, m, [0, 0]);
        for (k, &key) in order.iter().enumerate() {
            self.pairs[k] = built[key as u32 as usize];
        }
        drop(order);
        drop(built);
        let pairs = &self.pairs;
        // the contact storage: gather inputs zero, springs and flags merged
        keep_len(&mut self.touching, m);
        self.springs.set_len_like(m, &self.prev.springs);
        keep_len(&mut self.gath, 2 * m);
        if self.couples {
            keep_len(&mut self.couple, m);
        }
        {
            let (sg, sc) = (Shared::new(&mut self.gath), Shared::new(&mut self.couple));
            chunks(pool, m, 4 * PAIR_CHUNK, |lo, hi| {
                // SAFETY: chunks are disjoint
                unsafe {
                    sg.range(2 * lo, 2 * hi).fill(SideOut::default());
                    if !sc.is_empty() {
                        sc.range(lo, hi).fill(DVec3::ZERO);
                    }
                }
                false
            });
        }
        let prev = &self.prev;
        let (st, sh) = (Shared::new(&mut self.touching), self.springs.shared());
        if self.ids_unique {
            let p_start = &p_start;
            let perm = perm.as_deref();
            chunks(pool, n, pchunk, |lo, hi| {
                for a in lo..hi {
                    let (k0, k1) = (p_start[a] as usize, p_start[a + 1] as usize);
                    // SAFETY: the runs of disjoint particle ranges are disjoint
                    let (touch, mut springs) = unsafe { (st.range(k0, k1), sh.range(k0, k1)) };
                    // the old run of the same particle (none before the first list)
                    let o = perm.map_or(a, |pm| pm[a]);
                    let (mut j, j1) = match prev.p_start.get(o + 1) {
                        Some(&e) => (prev.p_start[o] as usize, e as usize),
                        None => (0, 0),
                    };
                    for k in k0..k1 {
                        let id_i = p.id[pairs[k][1] as usize];
                        while j < j1 && old_id[prev.pairs[j][1] as usize] < id_i {
                            j += 1;
                        }
                        let carried =
                            j < j1 && prev.touching[j] && old_id[prev.pairs[j][1] as usize] == id_i;
                        touch[k - k0] = carried;
                        if carried {
                            springs.put(k - k0, &prev.springs.get(j));
                        } else {
                            springs.zero(k - k0);
                        }
                    }
                }
                false
            });
        } else {
            // repeated ids: find P by id, then I by id in P's run, one spring
            // after the other (two could land in one slot)
            // SAFETY: only this thread writes
            unsafe {
                st.range(0, m).fill(false);
                sh.range(0, m).fill_zero();
            }
            let (index_of, _) = IdIndex::new(&p.id);
            for j in 0..prev.pairs.len() {
                if !prev.touching[j] {
                    continue;
                }
                let [a, b] = prev.pairs[j];
                let (id_p, id_i) = (old_id[a as usize], old_id[b as usize]);
                let Some(a) = index_of.get(id_p) else {
                    continue;
                };
                let run = p_start[a] as usize..p_start[a + 1] as usize;
                if let Some(k) = run.clone().find(|&k| p.id[pairs[k][1] as usize] == id_i) {
                    // SAFETY: only this thread writes
                    unsafe {
                        sh.set(k, &prev.springs.get(j));
                        *st.at(k) = true;
                    }
                }
            }
        }
        // gather lists: P runs are contiguous; I lists sorted by the id of P
        let mut i_start = vec![0u32; n + 1];
        for &[_, b] in pairs {
            i_start[b as usize + 1] += 1;
        }
        for k in 0..n {
            i_start[k + 1] += i_start[k];
        }
        // each entry's sort key: the id of P above the slot
        let mut fill = i_start.clone();
        let mut i_list = vec![0u64; m];
        for (k, &[a, b]) in pairs.iter().enumerate() {
            i_list[fill[b as usize] as usize] = (u64::from(p.id[a as usize]) << 32) | k as u64;
            fill[b as usize] += 1;
        }
        {
            let sl = Shared::new(&mut i_list);
            let i_start = &i_start;
            chunks(pool, n, pchunk, |lo, hi| {
                // SAFETY: the segments of disjoint particle ranges are disjoint
                let segs = unsafe { sl.range(i_start[lo] as usize, i_start[hi] as usize) };
                let base = i_start[lo] as usize;
                for k in lo..hi {
                    segs[i_start[k] as usize - base..i_start[k + 1] as usize - base]
                        .sort_unstable();
                }
                false
            });
        }
        // the gather order: particle k's terms where it is I, then where it
        // is P, from g_start[k] = i_start[k] + p_start[k]; slot k = (a, b)
        // has P's term at k + i_start[a + 1] and I's at x + p_start[b], x its
        // index in i_list (a permutation of the slots, so every place is
        // written once)
        let g_start: Vec<u32> = (0..=n).map(|k| i_start[k] + p_start[k]).collect();
        keep_len(&mut self.place, m);
        {
            // one u32 per element: a slot's two places are written by the
            // runs of two different particles
            let sp = Shared::new(self.place.as_flattened_mut());
            let (i_start, i_list, p_start) = (&i_start, &i_list, &p_start);
            chunks(pool, n, pchunk, |lo, hi| {
                for a in lo..hi {
                    for k in p_start[a] as usize..p_start[a + 1] as usize {
                        // SAFETY: the runs of distinct particles are distinct
                        unsafe { *sp.at(2 * k) = k as u32 + i_start[a + 1] };
                    }
                    let x0 = i_start[a] as usize;
                    for (x, &key) in i_list[x0..i_start[a + 1] as usize].iter().enumerate() {
                        let k = key as u32 as usize;
                        // SAFETY: distinct places hold distinct slots
                        unsafe { *sp.at(2 * k + 1) = (x0 + x) as u32 + p_start[a] };
                    }
                }
                false
            });
        }
        self.p_start = p_start;
        self.g_start = g_start;
        self.set_wall_gaps();
    }

    /// Each particle's smallest gap to a flat wall now (`wall_gap`), and no
    /// displacement since (`max_disp`).
    fn set_wall_gaps(&mut self) {
        let p = &self.particles;
        let per = self.cfg.domain.periodic;
        // a wall whose distance changes when a particle wraps around a
        // periodic axis gives no bound
        let bounded = self.walls.iter().all(|w| {
            let n = w.outward_normal.to_array();
            (0..3).all(|k| !per[k] || n[k] == 0.0)
        });
        let walls = &self.walls;
        self.wall_gap.clear();
        self.wall_gap.extend((0..p.len()).map(|k| {
            if walls.is_empty() || p.kind[k] != Kind::Free {
                f64::INFINITY
            } else if !bounded {
                f64::NEG_INFINITY
            } else {
                // NaN (a NaN position) stays NaN: no bound
                walls
                    .iter()
                    .map(|w| w.distance(p.pos[k]) - p.radius[k])
                    .fold(
                        f64::INFINITY,
                        |g, s| if s.is_nan() || s < g { s } else { g },
                    )
            }
        }));
        self.max_disp = 0.0;
    }
}

/// Whether every id in `ids` is distinct.
pub(super) fn ids_are_unique(ids: &[u32]) -> bool {
    IdIndex::new(ids).1
}

/// Particle index by id: a table when the ids are dense enough, else a
/// sorted list.
enum IdIndex {
    Table(Vec<u32>),
    Sorted(Vec<(u32, u32)>),
}

impl IdIndex {
    /// The index, and whether the ids are unique (they are unless a caller
    /// built `Particles` by hand with repeated ids).
    fn new(ids: &[u32]) -> (Self, bool) {
        let max = ids.iter().copied().max().unwrap_or(0) as usize;
        if max <= 4 * ids.len() + 1024 {
            let mut t = vec![u32::MAX; max + 1];
            let mut unique = true;
            for (k, &id) in ids.iter().enumerate() {
                unique &= t[id as usize] == u32::MAX;
                t[id as usize] = k as u32;
            }
            (IdIndex::Table(t), unique)
        } else {
            let mut v: Vec<(u32, u32)> = ids
                .iter()
                .enumerate()
                .map(|(k, &id)| (id, k as u32))
                .collect();
            v.sort_unstable();
            let unique = v.windows(2).all(|w| w[0].0 != w[1].0);
            (IdIndex::Sorted(v), unique)
        }
    }

    fn get(&self, id: u32) -> Option<usize> {
        match self {
            IdIndex::Table(t) => t
                .get(id as usize)
                .copied()
                .filter(|&k| k != u32::MAX)
                .map(|k| k as usize),
            IdIndex::Sorted(v) => v
                .binary_search_by_key(&id, |e| e.0)
                .ok()
                .map(|i| v[i].1 as usize),
        }
    }
}
