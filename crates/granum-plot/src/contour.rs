//! Marching squares: the iso-line `f(x, z) = level` of a gridded field as
//! line segments.
//!
//! Each grid cell with corners v00 = f(x_i, z_j), v10 = f(x_{i+1}, z_j),
//! v11 = f(x_{i+1}, z_{j+1}), v01 = f(x_i, z_{j+1}) is crossed on each edge
//! whose two corners lie on different sides of the level ("above" means
//! `v > level`), at the linearly interpolated point
//! `t = (level - a) / (b - a)`. Two crossings give one segment; four (a saddle)
//! are paired by the cell-centre mean: a corner on the other side of the
//! centre is cut off on its own. Cells with a non-finite corner are skipped,
//! and so are the zero-length segments of a grid node lying exactly on the level.

/// One line segment of a contour, `[(x0, z0), (x1, z1)]`.
pub type Segment = [(f64, f64); 2];

/// The contour `values = level` of a field on the grid `x` (nx) by `z` (nz),
/// `values[iz * nx + ix]`. Returns no segments when the shapes disagree.
pub fn marching_squares(x: &[f64], z: &[f64], values: &[f64], level: f64) -> Vec<Segment> {
    let (nx, nz) = (x.len(), z.len());
    let mut out = Vec::new();
    if nx < 2 || nz < 2 || values.len() != nx * nz || !level.is_finite() {
        return out;
    }
    let f = |ix: usize, iz: usize| values[iz * nx + ix];
    for iz in 0..nz - 1 {
        for ix in 0..nx - 1 {
            // Corners counter-clockwise from bottom-left: 00, 10, 11, 01.
            let c = [
                (x[ix], z[iz], f(ix, iz)),
                (x[ix + 1], z[iz], f(ix + 1, iz)),
                (x[ix + 1], z[iz + 1], f(ix + 1, iz + 1)),
                (x[ix], z[iz + 1], f(ix, iz + 1)),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            // Edges bottom (0-1), right (1-2), top (3-2), left (0-3), each
            // interpolated from its lower grid corner so that neighbouring
            // cells compute bit-identical points on a shared edge.
            let mut hits: [Option<(f64, f64)>; 4] = [None; 4];
            for (e, hit) in hits.iter_mut().enumerate() {
                let (a, b) = [(c[0], c[1]), (c[1], c[2]), (c[3], c[2]), (c[0], c[3])][e];
                if (a.2 > level) != (b.2 > level) {
                    let t = (level - a.2) / (b.2 - a.2);
                    *hit = Some((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
            let found: Vec<(f64, f64)> = hits.iter().flatten().copied().collect();
            // A grid node exactly on the level gives zero-length segments: drop them.
            let mut push = |s: Segment| {
                if s[0] != s[1] {
                    out.push(s);
                }
            };
            match found.len() {
                2 => push([found[0], found[1]]),
                4 => {
                    let centre = c.iter().map(|p| p.2).sum::<f64>() / 4.0;
                    let [b, r, t, l] = [0, 1, 2, 3].map(|e| hits[e].unwrap_or_default());
                    if (c[0].2 > level) != (centre > level) {
                        // Corners 00 and 11 are cut off.
                        push([l, b]);
                        push([r, t]);
                    } else {
                        // Corners 10 and 01 are cut off.
                        push([b, r]);
                        push([t, l]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Joins segments that share end points (bit-identical, as
/// [`marching_squares`] produces them) into polylines. A closed contour comes
/// back with its first point repeated at the end.
pub fn join_segments(segments: &[Segment]) -> Vec<Vec<(f64, f64)>> {
    use std::collections::HashMap;
    let key = |p: (f64, f64)| ((p.0 + 0.0).to_bits(), (p.1 + 0.0).to_bits());
    let mut at: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
    for (i, s) in segments.iter().enumerate() {
        at.entry(key(s[0])).or_default().push(i);
        at.entry(key(s[1])).or_default().push(i);
    }
    let mut used = vec![false; segments.len()];
    // Follows unused segments from `p`, appending their far ends.
    let walk = |p: (f64, f64), used: &mut Vec<bool>, line: &mut Vec<(f64, f64)>| {
        let mut p = p;
        while let Some(&i) = at[&key(p)].iter().find(|&&i| !used[i]) {
            used[i] = true;
            let s = segments[i];
            p = if key(s[0]) == key(p) { s[1] } else { s[0] };
            line.push(p);
        }
    };
    // Open chains first (start at an end point of degree 1), then loops.
    let mut order: Vec<usize> = (0..segments.len()).collect();
    order.sort_by_key(|&i| {
        let open = segments[i].iter().any(|&p| at[&key(p)].len() == 1);
        !open
    });
    let mut lines = Vec::new();
    for i in order {
        if used[i] {
            continue;
        }
        used[i] = true;
        let s = segments[i];
        let start = if at[&key(s[1])].len() == 1 {
            s[1]
        } else {
            s[0]
        };
        let end = if key(start) == key(s[0]) { s[1] } else { s[0] };
        let mut line = vec![start, end];
        walk(end, &mut used, &mut line);
        let mut back = Vec::new();
        walk(start, &mut used, &mut back);
        back.reverse();
        back.extend(line);
        lines.push(back);
    }
    lines
}
