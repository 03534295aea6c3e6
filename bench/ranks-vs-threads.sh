#!/usr/bin/env bash
# Two MPI ranks of one thread against one process of two threads on the same
# state, in alternating rounds (the machine's load drifts; each round's ratio
# compares runs made minutes apart at most):
#
#   bench/ranks-vs-threads.sh STATE [ROUNDS] [STEPS]
#
# STATE: a run's stage file (e.g. RUN/stage_fill.bin, the shear state of a
# settled bed) or a LAMMPS data file (*.data: the reference case). Needs the
# MPI build: cargo build --release -p granum --features mpi. Prints each
# run's lines of `granum bench ranks` and each round's ratios
# (2 ranks x 1 thread) / (1 rank x 2 threads), with the slabs cut again by
# the ranks' speed and by particle count only (as a run does); the digests
# must agree. Ends with the medians of the ratios and the ratios of the
# fastest runs, with the 5-95 % range of each median over rounds drawn
# again (bootstrap). The threaded run goes first and again last in each round:
# their mean is the round's baseline, and the ratio of the two (second /
# first) is the machine's own drift within a round, the noise floor to
# read the ratios against.
set -euo pipefail
cd "$(dirname "$0")/.."
STATE=${1:?give a stage file or a LAMMPS data file}
ROUNDS=${2:-3}
STEPS=${3:-2020}
BIN=${GRANUM:-target/release/granum}
case "$STATE" in
  *.data) SRC=(--lammps-data "$STATE") ;;
  *) SRC=(--from "$STATE") ;;
esac
rate() { sed -n 's/.*: \([0-9.e+]*\) particle-steps\/s.*/\1/p' | head -1; }
# Open MPI binds each of 2 ranks to a core; BIND=none leaves the placement
# to the kernel, as for threads (BIND=core: the default binding)
BIND=${BIND:-none}
mpi2() {
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    mpirun --bind-to "$BIND" -n 2 "$BIN" bench ranks "${SRC[@]}" --steps "$STEPS" --threads 1 "$@"
}
threads2() {
  "$BIN" bench ranks "${SRC[@]}" --steps "$STEPS" --threads 2
}
# each round's four rates, for the summary at the end
RATES=()
for r in $(seq 1 "$ROUNDS"); do
  a=$(threads2)
  b=$(mpi2 --balance time)
  c=$(mpi2 --balance count)
  d=$(threads2)
  echo "round $r:"
  echo "  $a"
  echo "$b" | sed 's/^/  /'
  echo "$c" | sed 's/^/  /'
  echo "  $d"
  ra=$(echo "$a" | rate); rb=$(echo "$b" | rate); rc=$(echo "$c" | rate); rd=$(echo "$d" | rate)
  python3 -c "m = ($ra + $rd) / 2; print(f'  ratio (2 ranks x 1) / (1 rank x 2 threads): slabs by speed {$rb / m:.3f}, by count {$rc / m:.3f}; threads again / first {$rd / $ra:.3f}')"
  RATES+=("$ra,$rb,$rc,$rd")
done
# the medians of the rounds' ratios, and the ratio of each variant's
# fastest run to the threaded run's fastest
python3 - "${RATES[@]}" <<'PY'
import random, statistics, sys
rows = [tuple(map(float, a.split(","))) for a in sys.argv[1:]]
speed = [2 * b / (a + d) for a, b, _, d in rows]
count = [2 * c / (a + d) for a, _, c, d in rows]
drift = sorted(d / a for a, _, _, d in rows)
best = [max(col) for col in zip(*rows)]
threads = max(best[0], best[3])
def band(x):
    """The 5-95 % range of the median over rounds drawn again (fixed seed)."""
    rng = random.Random(1)
    m = sorted(statistics.median(rng.choices(x, k=len(x))) for _ in range(2000))
    return f"{m[100]:.2f}-{m[1899]:.2f}"
print(f"summary over {len(rows)} rounds: median ratio slabs by speed {statistics.median(speed):.3f} "
      f"(5-95 % of the median over rounds drawn again: {band(speed)}), "
      f"by count {statistics.median(count):.3f} ({band(count)}); "
      f"rounds at 0.9 or above: by speed {sum(x >= 0.9 for x in speed)}, by count {sum(x >= 0.9 for x in count)}")
print(f"  fastest runs: by speed {best[1] / threads:.3f}, by count {best[2] / threads:.3f}; "
      f"threads again / first: median {statistics.median(drift):.3f}, range {drift[0]:.3f}-{drift[-1]:.3f}")
PY
