#!/usr/bin/env python3
"""Cell level of the MercuryDPM cross-check: analyses the small split-bottom
cells run by both codes the same way and writes the comparison.

    scripts/mercurydpm-cell-check.py RUNS_DIR OUT_DIR

RUNS_DIR holds granum run directories `granum_{torsion,rolling}_s{1,2}[_removed]`
(`granum run`, with store_samples = true) and MercuryDPM cell directories
`mercury_{torsion,rolling}_s{1,2}` (tools/mercurydpm/cell.cpp). Needs
target/release/granum and target/mercurydpm/bin/MercuryCG. For each run and
for the full window (t = 500..1500) and its two halves it coarse-grains
(granum: `granum cg DIR --window`; MercuryDPM: `granum cg --mercury` and
MercuryCG on the same .data/.fstat files) and measures with
scripts/xcheck-profile.py (which reproduces granum's own metrics.json to the
last bit on granum's fields). Writes OUT_DIR/summary.json,
OUT_DIR/summary.md and per run its profiles (profiles_*.csv).
"""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
GRANUM = os.path.join(ROOT, "target/release/granum")
MERCURYCG = os.path.join(ROOT, "target/mercurydpm/bin/MercuryCG")
PROFILE = os.path.join(HERE, "xcheck-profile.py")
W, L, H = 20.0, 5.0, 15.0
NX, NZ = 40, 30
WINDOWS = {"full": (500.0, 1500.0), "first": (500.0, 1000.0), "second": (1000.0, 1500.0)}


def sh(*cmd, cwd=None):
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{r.stdout}\n{r.stderr}")
    return r.stdout


def measure(args):
    return json.loads(sh(sys.executable, PROFILE, *args))


def granum_run(d):
    run = json.load(open(os.path.join(d, "run.json")))
    bed = run["bed_height"]
    out = {"bed_height": bed, "removed_from_walls": run["removed_from_walls"],
           "in_walls_at_end": run.get("in_walls_at_end"), "wall_seconds": run["wall_seconds"],
           "n_free": run["n_free"], "n_fixed": run["n_fixed"], "windows": {}}
    for name, (t0, t1) in WINDOWS.items():
        cg = os.path.join(d, f"xcheck_{name}")
        sh(GRANUM, "cg", d, "--window", str(t0), str(t1), "--out", cg)
        m = measure(["--npz", os.path.join(cg, "fields.npz"), "--bed-height", str(bed),
                     "--half-width", str(W / 2), "--dvy", "central"])
        mf = measure(["--npz", os.path.join(cg, "fields.npz"), "--bed-height", str(bed),
                      "--half-width", str(W / 2), "--dvy", "field"])
        m["s_over_d_gradient_field"] = mf["s_over_d"]
        out["windows"][name] = {"granum_cg": m}
    return out


def cell_txt(d):
    info = {}
    for line in open(os.path.join(d, "cell.txt")):
        w = line.split()
        info[w[0]] = dict(zip(w[1::2], w[2::2]))
    return info


def mercury_run(d):
    info = cell_txt(d)
    n_fixed = int(info["walls"]["fixed"])
    mapping = os.path.join(d, "granum-mapping.toml")
    with open(mapping, "w") as f:
        f.write("[particles]\ndensity = 1.909859317102744\n"
                f"fixed_ids = [[0, {n_fixed - 1}]]\n[box]\nperiodic = [\"y\"]\n")
    data, fstat = os.path.join(d, "shear.data"), os.path.join(d, "shear.fstat")
    out = {"n_fixed": n_fixed, "n_free": int(info["shear"]["free"]),
           "in_walls_at_end": int(info["shear"]["in_walls"]),
           "wall_seconds": float(info["shear"]["wall_seconds"]), "windows": {}}
    for name, (t0, t1) in WINDOWS.items():
        cg = os.path.join(d, f"xcheck_{name}")
        sh(GRANUM, "cg", "--mercury", data, fstat, "--mapping", mapping, "--region",
           str(-W / 2), str(W / 2), "0", str(H), "--grid", str(NX), str(NZ), "--width", "1",
           "--window", str(t0), str(t1), "--blocks", "5", "--out", cg)
        common = ["--data", data, "--n-fixed", str(n_fixed), "--half-width", str(W / 2)]
        m = measure(["--npz", os.path.join(cg, "fields.npz"), "--dvy", "central"] + common)
        stat = os.path.abspath(os.path.join(d, f"xcheck_{name}.XZ.stat"))
        # a run made before cell.cpp changed into its directory names its files
        # after the directory it was given (DIR/shear), which MercuryCG reads
        # from the run's own directory: a link DIR/DIR -> . resolves them
        base = os.path.basename(os.path.abspath(d))
        link = os.path.join(d, base)
        if not os.path.exists(link):
            os.symlink(".", link)
        sh(MERCURYCG, "shear", "-coordinates", "XZ", "-function", "Gauss", "-w", "1",
           "-nx", str(NX), "-nz", str(NZ), "-x", str(-W / 2), str(W / 2), "-z", "0", str(H),
           "-timeaverage", "-tmin", str(t0), "-tmax", str(t1), "-o", stat, cwd=d)
        mc = measure(["--mercurycg", stat] + common)
        out["bed_height"] = m["bed_height"]
        out["windows"][name] = {"granum_cg": m, "mercurycg": mc}
    return out


def write_profiles(path, runs):
    cols = [(k, v) for k, v in runs]
    xs = cols[0][1]["profile_x"]
    with open(path, "w") as f:
        f.write("x," + ",".join(k for k, _ in cols) + "\n")
        for i, x in enumerate(xs):
            f.write(f"{x}," + ",".join(f"{v['profile'][i]:.6g}" for _, v in cols) + "\n")


def fmt(v, p=4):
    return "–" if v is None else f"{v:.{p}f}"


def main():
    runs_dir, out_dir = sys.argv[1], sys.argv[2]
    os.makedirs(out_dir, exist_ok=True)
    summary = {}
    for res in ("torsion", "rolling"):
        for seed in (1, 2):
            for kind in ("granum", "granum_removed", "mercury"):
                name = f"{kind.split('_')[0]}_{res}_s{seed}" + ("_removed" if kind == "granum_removed" else "")
                d = os.path.join(runs_dir, name)
                done = os.path.exists(os.path.join(d, "metrics.json")) if kind != "mercury" else (
                    os.path.exists(os.path.join(d, "cell.txt"))
                    and any(l.startswith("shear ") for l in open(os.path.join(d, "cell.txt"))))
                if not done:
                    print(f"{name}: not finished, left out", file=sys.stderr)
                    continue
                summary[name] = mercury_run(d) if kind == "mercury" else granum_run(d)
                print(f"{name}: analysed", file=sys.stderr)
    # profiles of the full window, one file per resistance
    for res in ("torsion", "rolling"):
        cols = []
        for name, r in summary.items():
            if f"_{res}_" not in name:
                continue
            w = r["windows"]["full"]
            cols.append((f"{name} granum cg", w["granum_cg"]))
            if "mercurycg" in w:
                cols.append((f"{name} MercuryCG", w["mercurycg"]))
        if cols:
            write_profiles(os.path.join(out_dir, f"profiles_{res}.csv"), cols)
    slim = json.loads(json.dumps(summary))
    for r in slim.values():
        for w in r["windows"].values():
            for m in w.values():
                m.pop("profile_x", None)
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(slim, f, indent=1)
    lines = ["| run | analysis | window | S/d (central differences; gradient field) | interior peak √K2/p (x) | wall-adjacent max | ⟨ρ⟩ | ⟨p⟩ | bed height | in walls at end |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in summary.items():
        for wname, w in r["windows"].items():
            for how, m in w.items():
                sg = m.get("s_over_d_gradient_field")
                sd = fmt(m['s_over_d'], 2) + ("" if sg is None else f"; {sg:.2f}")
                lines.append(f"| {name} | {how} | {wname} | {sd} | {fmt(m['skew_max_inner'])} ({m['x_at_skew_max_inner']:+.2f}) | "
                             f"{fmt(m['skew_wall'])} | {fmt(m['density_mean'], 3)} | {fmt(m['p_mean'], 3)} | {fmt(r['bed_height'], 2)} | {r.get('in_walls_at_end')} |")
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    comp = comparison(summary)
    with open(os.path.join(out_dir, "comparison.md"), "w") as f:
        f.write(comp)
    print(comp)


def sd(v):
    v = [x for x in v if x is not None]
    if len(v) < 2:
        return None
    m = sum(v) / len(v)
    return (sum((x - m) ** 2 for x in v) / (len(v) - 1)) ** 0.5


def comparison(summary):
    """Per resistance and code: the mean over the beds, the spread between
    the beds (standard deviation) and between the two half windows (the mean
    over the beds of the half windows' standard deviation)."""
    keys = [("s_over_d", "S/d", 2), ("skew_max_inner", "interior peak √K2/p", 4),
            ("skew_wall", "wall-adjacent max", 4), ("p_mean", "⟨p⟩", 2), ("density_mean", "⟨ρ⟩", 3)]
    out = ["| resistance | code, analysis | beds | " + " | ".join(k[1] for k in keys) + " |",
           "|---|---|---|" + "---|" * len(keys)]
    for res in ("torsion", "rolling"):
        for label, prefix, how in [("granum (kept), granum CG", "granum", "granum_cg"),
                                   ("granum (removed), granum CG", "granum_removed", "granum_cg"),
                                   ("MercuryDPM, granum cg --mercury", "mercury", "granum_cg"),
                                   ("MercuryDPM, MercuryCG", "mercury", "mercurycg")]:
            runs = []
            for seed in (1, 2):
                name = (f"granum_{res}_s{seed}_removed" if prefix == "granum_removed"
                        else f"{prefix}_{res}_s{seed}")
                if name in summary and how in summary[name]["windows"]["full"]:
                    runs.append(summary[name]["windows"])
            if not runs:
                continue
            cells = []
            for k, _, dg in keys:
                full = [r["full"][how][k] for r in runs]
                halves = [sd([r["first"][how][k], r["second"][how][k]]) for r in runs]
                m = sum(full) / len(full)
                bed = sd(full)
                win = sum(h for h in halves if h is not None) / len(halves)
                cells.append(f"{m:.{dg}f} (beds ± {'–' if bed is None else f'{bed:.{dg}f}'}, windows ± {win:.{dg}f})")
            out.append(f"| {res} | {label} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
