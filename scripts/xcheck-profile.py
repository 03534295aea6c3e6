#!/usr/bin/env python3
"""The study's measures (docs/physics.md section 4.5) from time-averaged XZ
fields of either code, for the MercuryDPM cross-check (docs/results/mercurydpm/).

    xcheck-profile.py --npz FIELDS.npz --bed-height H --half-width W2 [--dvy central|field]
    xcheck-profile.py --mercurycg FILE.stat --bed-height H --half-width W2

--npz reads granum's fields.npz (a granum run, or `granum cg --mercury` of
MercuryDPM output); --mercurycg reads MercuryCG's time-averaged XZ .stat file
(StandardFields, Gauss). Prints one JSON object: S/d (0.6 threshold of the
normalised strain rate, rows with 5 <= z/(H/26) <= 20), the z-averaged
sqrt(K2)/p profile with its interior maximum (|x| <= W/2 - 3 w) and where it
is, the wall-adjacent maximum, the mean density and pressure over the window
rows. The strain rate dV_y/dx is granum's gradient field (`--dvy field`,
default for --npz) or central differences of V_y on the grid (`--dvy
central`, the only choice for MercuryCG, which writes no gradients).

Plain Python 3, no packages: the .npy arrays in the .npz are read with
zipfile and struct. `bed_height_of_data` gives a MercuryDPM run's bed height
from its last .data frame (the 95th percentile of the flow particles' tops,
as granum's run.json measures it).
"""
import argparse
import ast
import json
import math
import struct
import sys
import zipfile

CUTOFF = 3.0  # CG cutoff in units of w (both codes: Gauss, cutoff 3 w)


def read_npy(blob):
    if blob[:6] != b"\x93NUMPY":
        raise ValueError("not a .npy array")
    major = blob[6]
    hl = struct.unpack("<H" if major == 1 else "<I", blob[8:10] if major == 1 else blob[8:12])[0]
    start = 10 if major == 1 else 12
    header = ast.literal_eval(blob[start:start + hl].decode("latin1"))
    if header["descr"] != "<f8" or header["fortran_order"]:
        raise ValueError(f"unsupported array {header}")
    shape = header["shape"]
    n = 1
    for s in shape:
        n *= s
    data = struct.unpack(f"<{n}d", blob[start + hl:start + hl + 8 * n])
    return shape, data


class Grid:
    """Fields on nx x nz points; f[name][ix][iz] (tensors as 9 lists, row-major ij)."""

    def __init__(self, x, z):
        self.x, self.z = list(x), list(z)
        self.rho = self.vy = self.p = self.dvy = None
        self.skew = None  # (s_xy, s_yz, s_xz) per point


def from_npz(path, dvy_mode):
    zf = zipfile.ZipFile(path)
    arr = {}
    for name in ("x", "z", "density", "velocity", "pressure", "dvy_dx", "contact_stress"):
        arr[name] = read_npy(zf.read(name + ".npy"))
    (nx,), x = arr["x"]
    (nz,), z = arr["z"]
    g = Grid(x, z)
    at2 = lambda a, ix, iz: a[1][ix * nz + iz]
    g.rho = [[at2(arr["density"], ix, iz) for iz in range(nz)] for ix in range(nx)]
    g.p = [[at2(arr["pressure"], ix, iz) for iz in range(nz)] for ix in range(nx)]
    v = arr["velocity"][1]
    g.vy = [[v[(ix * nz + iz) * 3 + 1] for iz in range(nz)] for ix in range(nx)]
    c = arr["contact_stress"][1]

    def skew(ix, iz):
        s = c[(ix * nz + iz) * 9:(ix * nz + iz) * 9 + 9]
        return (0.5 * (s[1] - s[3]), 0.5 * (s[5] - s[7]), 0.5 * (s[2] - s[6]))

    g.skew = [[skew(ix, iz) for iz in range(nz)] for ix in range(nx)]
    if dvy_mode == "field":
        g.dvy = [[at2(arr["dvy_dx"], ix, iz) for iz in range(nz)] for ix in range(nx)]
    else:
        g.dvy = central(g)
    return g


def from_mercurycg(path):
    rows = []
    with open(path) as f:
        lines = f.read().splitlines()
    for k, line in enumerate(lines[2:], start=3):
        w = line.split()
        if not w:
            continue
        try:
            rows.append([float(v) for v in w])
        except ValueError:
            sys.exit(f"{path}:{k}: not a row of numbers")
    if not rows or len(rows[0]) < 32:
        sys.exit(f"{path}: expected StandardFields rows of 32 columns (time x z ...)")
    xs = sorted({r[1] for r in rows})
    zs = sorted({r[2] for r in rows})
    ix = {x: i for i, x in enumerate(xs)}
    iz = {z: i for i, z in enumerate(zs)}
    nx, nz = len(xs), len(zs)
    g = Grid(xs, zs)
    g.rho = [[0.0] * nz for _ in range(nx)]
    g.vy = [[0.0] * nz for _ in range(nx)]
    g.p = [[0.0] * nz for _ in range(nx)]
    g.skew = [[(0.0, 0.0, 0.0)] * nz for _ in range(nx)]
    for r in rows:
        i, j = ix[r[1]], iz[r[2]]
        rho = r[4]
        mom = r[5:8]
        flux = r[8:14]  # xx xy xz yy yz zz
        cs = r[14:23]   # xx xy xz yx yy yz zx zy zz
        g.rho[i][j] = rho
        g.vy[i][j] = mom[1] / rho if rho > 0 else 0.0
        kin_trace = 0.0
        if rho > 0:
            kin_trace = (flux[0] - mom[0] ** 2 / rho) + (flux[3] - mom[1] ** 2 / rho) + (flux[5] - mom[2] ** 2 / rho)
        g.p[i][j] = (cs[0] + cs[4] + cs[8] + kin_trace) / 3.0
        g.skew[i][j] = (0.5 * (cs[1] - cs[3]), 0.5 * (cs[5] - cs[7]), 0.5 * (cs[2] - cs[6]))
    g.dvy = central(g)
    return g


def central(g):
    nx, nz = len(g.x), len(g.z)
    out = [[0.0] * nz for _ in range(nx)]
    for i in range(nx):
        a, b = max(i - 1, 0), min(i + 1, nx - 1)
        for j in range(nz):
            out[i][j] = (g.vy[b][j] - g.vy[a][j]) / (g.x[b] - g.x[a])
    return out


def row_peak(x, gr):
    imax = max(range(len(gr)), key=lambda i: gr[i])
    gmax = gr[imax]
    if not gmax > 0:
        return None
    if imax == 0 or imax + 1 >= len(gr) or gr[imax - 1] <= 0 or gr[imax + 1] <= 0:
        return imax, gmax
    x0, x1, x2 = x[imax - 1], x[imax], x[imax + 1]
    y0, y1, y2 = math.log(gr[imax - 1]), math.log(gmax), math.log(gr[imax + 1])
    d01 = (y1 - y0) / (x1 - x0)
    d12 = (y2 - y1) / (x2 - x1)
    d012 = (d12 - d01) / (x2 - x0)
    if d012 >= 0:
        return imax, gmax
    xs = min(max(0.5 * (x0 + x1) - d01 / (2 * d012), x0), x2)
    peak = math.exp(y0 + d01 * (xs - x0) + d012 * (xs - x0) * (xs - x1))
    return imax, max(peak, gmax)


def band(x, gr, t=0.6):
    pk = row_peak(x, gr)
    if pk is None:
        return None
    i0, peak = pk
    gh = [v / peak for v in gr]
    cross = lambda i, j: x[i] + (t - gh[i]) / (gh[j] - gh[i]) * (x[j] - x[i])
    il = i0
    while True:
        if il == 0:
            return None
        if gh[il - 1] <= t:
            xl = cross(il, il - 1)
            break
        il -= 1
    ir = i0
    while True:
        if ir + 1 >= len(gr):
            return None
        if gh[ir + 1] <= t:
            xr = cross(ir, ir + 1)
            break
        ir += 1
    return xl, xr


def measures(g, bed_height, half_width, width=1.0):
    s = bed_height / 26.0
    zlo, zhi = 5.0 * s, 20.0 * s
    rows = [j for j, z in enumerate(g.z) if zlo <= z <= zhi]
    nx = len(g.x)
    widths, centres = [], []
    for j in rows:
        b = band(g.x, [g.dvy[i][j] for i in range(nx)])
        if b:
            widths.append(b[1] - b[0])
            centres.append(0.5 * (b[0] + b[1]))
    prof = []
    for i in range(nx):
        acc = 0.0
        for j in rows:
            sx = g.skew[i][j]
            acc += math.sqrt(sx[0] ** 2 + sx[1] ** 2 + sx[2] ** 2) / g.p[i][j]
        prof.append(acc / len(rows))
    inner = half_width - CUTOFF * width
    ii = [i for i in range(nx) if abs(g.x[i]) <= inner]
    wi = [i for i in range(nx) if abs(g.x[i]) > inner]
    ki = max(ii, key=lambda i: prof[i])
    kw = max(wi, key=lambda i: prof[i]) if wi else None
    cells = [(i, j) for i in range(nx) for j in rows]
    return {
        "z_window": [zlo, zhi],
        "n_rows": len(rows),
        "n_defined_rows": len(widths),
        "s_over_d": sum(widths) / len(widths) if widths else None,
        "band_centre": sum(centres) / len(centres) if centres else None,
        "skew_max_inner": prof[ki],
        "x_at_skew_max_inner": g.x[ki],
        "skew_wall": prof[kw] if kw is not None else None,
        "x_at_skew_wall": g.x[kw] if kw is not None else None,
        "density_mean": sum(g.rho[i][j] for i, j in cells) / len(cells),
        "p_mean": sum(g.p[i][j] for i, j in cells) / len(cells),
        "profile_x": g.x,
        "profile": prof,
    }


def bed_height_of_data(path, n_fixed):
    """95th percentile of the flow particles' tops in the last .data frame."""
    last = None
    with open(path) as f:
        while True:
            head = f.readline()
            if not head:
                break
            n = int(head.split()[0])
            body = [f.readline() for _ in range(n)]
            last = body
            # ghosts may follow the N real particles: skip to the next header
            pos = f.tell()
            while True:
                line = f.readline()
                if not line:
                    break
                if len(line.split()) == 8:
                    f.seek(pos)
                    break
                pos = f.tell()
    tops = sorted(float(w[2]) + float(w[6]) for w in (l.split() for l in last[n_fixed:]))
    k = round((len(tops) - 1) * 0.95)
    return tops[k]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--npz")
    src.add_argument("--mercurycg")
    ap.add_argument("--bed-height", type=float)
    ap.add_argument("--data", help="MercuryDPM .data file: the bed height from its last frame")
    ap.add_argument("--n-fixed", type=int, default=0, help="fixed particles listed first in --data")
    ap.add_argument("--half-width", type=float, required=True)
    ap.add_argument("--dvy", choices=["field", "central"], default=None)
    a = ap.parse_args()
    if a.bed_height is None:
        if not a.data:
            ap.error("give --bed-height or --data")
        a.bed_height = bed_height_of_data(a.data, a.n_fixed)
    if a.npz:
        g = from_npz(a.npz, a.dvy or "field")
        how = a.dvy or "field"
    else:
        if a.dvy == "field":
            ap.error("MercuryCG writes no gradient field: use --dvy central")
        g = from_mercurycg(a.mercurycg)
        how = "central"
    m = measures(g, a.bed_height, a.half_width)
    m["bed_height"] = a.bed_height
    m["dvy_dx"] = how
    print(json.dumps(m))


if __name__ == "__main__":
    main()
