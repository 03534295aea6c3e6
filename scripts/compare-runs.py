#!/usr/bin/env python3
"""Compares the headline metrics of finished granum runs, pairwise.

Usage: compare-runs.py RUN_A RUN_B [RUN_C RUN_D ...]

Pairs are (A, B), (C, D), ...; each run directory must hold metrics.json
(written by `granum run` / `granum analyze`). For every quantity the script
prints both values with their block-average standard errors, the difference
and that difference in units of the combined error sqrt(se_a^2 + se_b^2).
"""
import json
import math
import sys
from pathlib import Path

QUANTITIES = [
    ("S/d (time-averaged fields)", lambda m: m["s_over_d"]),
    ("S/d (centre-aligned)", lambda m: m["aligned"]["s_over_d"]),
    ("peak sqrt(K2)/p, interior", lambda m: m["skew_max_inner"]),
    ("peak sqrt(K2)/p, aligned", lambda m: m["aligned"]["skew_peak"]),
    ("sqrt(K2)/p outside the band", lambda m: m["skew_outside"]),
    ("sqrt(K2)/p at the wall", lambda m: m["skew_wall"]),
]


def load(run):
    path = Path(run) / "metrics.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"{path}: cannot read metrics ({e})")


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        sys.exit(__doc__)
    for a, b in zip(argv[0::2], argv[1::2]):
        ma, mb = load(a), load(b)
        print(f"\n{a}  vs  {b}")
        print(f"{'quantity':32} {'A':>18} {'B':>18} {'B - A':>10} {'sigmas':>7}")
        for name, get in QUANTITIES:
            try:
                qa, qb = get(ma), get(mb)
            except (KeyError, TypeError):
                print(f"{name:32} {'(missing)':>18}")
                continue
            va, sa, vb, sb = qa["value"], qa["stderr"], qb["value"], qb["stderr"]
            comb = math.hypot(sa, sb)
            z = (vb - va) / comb if comb > 0 else float("nan")
            print(f"{name:32} {va:9.4f} ± {sa:6.4f} {vb:9.4f} ± {sb:6.4f} {vb - va:+10.4f} {z:+7.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
