#!/usr/bin/env python3
"""Prints the campaign-by-campaign tables of docs/results/paper/README.md
from a collected study table (default: docs/results/paper/study.csv).

    scripts/paper-campaign-tables.py [STUDY_CSV]

One markdown table per campaign, one row per value that has results. Errors
are the ones the findings use: for a point of several beds the larger of the
block error of their mean and their standard error sd/sqrt(K). Every other
readout of every point is in the collected report.md.
"""
import csv
import math
import sys
from pathlib import Path

VARIED = {
    "A": ("μ_s", "sliding resistance (μ_s varied, μ_r = μ_t = 0)"),
    "B": ("μ_r", "rolling resistance (μ_r varied, μ_t = 0)"),
    "C": ("μ_t", "torsion resistance (μ_t varied, μ_r = 0)"),
    "D": ("μ_r", "rolling resistance with strong torsion (μ_r varied, μ_t = 10)"),
    "E": ("μ_t", "torsion resistance with strong rolling (μ_t varied, μ_r = 10)"),
    "F": ("μ_r = μ_t", "rolling and torsion together (μ_r = μ_t varied)"),
}


def num(r, k):
    v = r.get(k, "")
    return float(v) if v not in ("", None) else None


def err(r, k, sd_k):
    """The findings' error: max(block error of the mean, sd / sqrt(K))."""
    e, sd, n = num(r, k), num(r, sd_k), num(r, "replicas")
    if sd is not None and n and n > 1:
        return max(e or 0.0, sd / math.sqrt(n))
    return e


def fmt(x, n=2):
    return "–" if x is None else f"{x:.{n}f}".replace("-", "−")


def per_bed(r, k, single):
    """A per-bed list as 'a | b', or the single value."""
    v = r.get(k, "")
    if v:
        return " \\| ".join(fmt(float(x), 1) if x else "–" for x in v.split("|"))
    return fmt(num(r, single), 1)


def place(r):
    x = per_bed(r, "x_peak_beds", "x_peak")
    f = num(r, "peak_in_band")
    n = num(r, "replicas") or 1
    if f is None:
        band = "–"
    elif n > 1:
        band = f"inside in {round(f * n)} of {int(n)} beds"
    else:
        band = "inside" if f >= 0.5 else "outside"
    return f"x = {x}, {band}"


def steady(r):
    beds = r.get("t_steady_beds", "")
    if beds:
        return " \\| ".join(f"{float(t):.0f}" if t else "refused" for t in beds.split("|"))
    t = num(r, "t_steady")
    return "refused" if t is None else f"{t:.0f}"


def main():
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/results/paper/study.csv")
    rows = list(csv.DictReader(path.open()))
    for camp, (var, title) in VARIED.items():
        done = [r for r in rows if r["campaign"] == camp and r["s_over_d"]]
        if not done:
            continue
        print(f"### {camp}: {title}\n")
        print(f"| {var} | S/d | S/d, blocks' own (mean ± sd) | wander [d] "
              "| peak √K2/p away from the walls | its place | outside the band "
              "| p | steady from t | beds |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for r in sorted(done, key=lambda r: float(r["value"])):
            s, se = num(r, "s_over_d"), err(r, "s_over_d_err", "s_replica_sd")
            pk = num(r, "peak_sqrtK2_over_p")
            pe = err(r, "peak_sqrtK2_over_p_err", "peak_replica_sd")
            print(f"| {r['value']} | {fmt(s)} ± {fmt(se)} "
                  f"| {fmt(num(r, 's_blocks_mean'))} ± {fmt(num(r, 's_blocks_std'))} "
                  f"| {fmt(num(r, 'centre_wander'))} | {fmt(pk, 4)} ± {fmt(pe, 4)} "
                  f"| {place(r)} | {fmt(num(r, 'outside_sqrtK2_over_p'), 4)} "
                  f"| {fmt(num(r, 'p'))} | {steady(r)} | {r['replicas'] or 1} |")
        print()


if __name__ == "__main__":
    main()
