#!/usr/bin/env python3
"""Projected strong and weak scaling of one cell over MPI ranks, from the
counts of `granum bench decomposition` (a model, not a measurement).

    granum bench decomposition --from BIG/stage_fill.bin > big.txt
    granum bench decomposition --from PAPER/stage_fill.bin > paper.txt
    bench/project-scaling.py big.txt paper.txt

Strong scaling: the cell of the first file at each rank count it lists.
Weak scaling: a slab of the second file's 2-rank row per rank (its owned
particles, ghosts and bytes sent per step), the cell growing with the
ranks. Per step, the slowest rank's

    compute   (owned + GHOST_COST * ghosts) * SECONDS_PER_PARTICLE_STEP
    exchange  2 (P - 1) * LATENCY + (mean bytes sent) / BANDWIDTH
    view      N * VIEW_BYTES / VIEW_EVERY / BANDWIDTH  (the cell gathered)
    lists     (owned + ghosts) * (BUILD_SECONDS / BUILD_EVERY
                                  + MIGRATION_SECONDS / MIGRATION_EVERY)

(one process: no ghosts, exchange, view or migrations). One rank waiting
for another is not modelled. The constants below are the assumptions;
docs/parallel.md says where each was measured.
"""
import sys

SECONDS_PER_PARTICLE_STEP = 1.0e-7  # one core, measured on the ranks
GHOST_COST = 0.25  # a ghost's share of a particle's work
BUILD_SECONDS, BUILD_EVERY = 3.0e-7, 52  # in-place list build, per particle
MIGRATION_SECONDS, MIGRATION_EVERY = 2.1e-6, 1010  # per particle
VIEW_BYTES, VIEW_EVERY = 721, 201  # per particle (2.13 contacts), steps
LATENCY, BANDWIDTH = 2e-6, 10e9  # per message; bytes per second per rank


def rows(path):
    """(particles, {ranks: (owned, ghosts, mean bytes sent)}) of one output."""
    with open(path) as f:
        lines = f.read().splitlines()
    n = int(lines[0].split(": ")[1].split()[0])
    out = {}
    for line in lines[2:]:
        c = line.split()
        out[int(c[0])] = (int(c[1]), int(c[3]), int(c[5]))
    return n, out


def step_ms(n, p, owned, ghosts, sent):
    """The four terms and their sum, in ms per step."""
    compute = (owned + GHOST_COST * ghosts) * SECONDS_PER_PARTICLE_STEP
    held = owned + ghosts
    lists = held * BUILD_SECONDS / BUILD_EVERY
    if p == 1:
        exchange = view = 0.0
    else:
        exchange = 2 * (p - 1) * LATENCY + sent / BANDWIDTH
        view = n * VIEW_BYTES / VIEW_EVERY / BANDWIDTH
        lists += held * MIGRATION_SECONDS / MIGRATION_EVERY
    terms = [1e3 * t for t in (compute, exchange, view, lists)]
    return terms + [sum(terms)]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    n, big = rows(sys.argv[1])
    t = step_ms(n, 1, n, 0, 0)
    one = t[4]
    print(f"Strong scaling, N = {n}: one process {one:.1f} ms per step")
    print("| ranks | compute | exchange | view gather | lists + migrations "
          "| ms per step | speed-up | efficiency |")
    print("|---|---|---|---|---|---|---|---|")
    print(f"| 1 | {t[0]:.2f} | {t[1]:.3f} | {t[2]:.3f} | {t[3]:.3f} | {t[4]:.2f} | 1.0 | 100 % |")
    for p, (owned, ghosts, sent) in sorted(big.items()):
        if p == 1:
            continue
        t = step_ms(n, p, owned, ghosts, sent)
        s = one / t[4]
        print(f"| {p} | {t[0]:.2f} | {t[1]:.3f} | {t[2]:.3f} | {t[3]:.3f} | {t[4]:.2f} "
              f"| {s:.1f} | {100 * s / p:.0f} % |")
    _, paper = rows(sys.argv[2])
    owned, ghosts, sent = paper[2]
    print()
    print(f"Weak scaling, a slab per rank ({owned} particles, {ghosts} ghosts, "
          f"{sent} B sent per step: the second file's 2-rank row)")
    print("| ranks | particles | ms per step | efficiency |")
    print("|---|---|---|---|")
    base = step_ms(owned, 1, owned, 0, 0)[-1]
    for p in [1, 2, 4, 8, 16, 32, 64]:
        # one rank holds no ghosts
        t = step_ms(p * owned, p, owned, ghosts, sent)[-1] if p > 1 else base
        print(f"| {p} | {p * owned} | {t:.2f} | {100 * base / t:.0f} % |")


if __name__ == "__main__":
    main()
