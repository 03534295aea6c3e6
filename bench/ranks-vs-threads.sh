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
# the ranks' speed (as a run does) and by particle count only; the digests
# must agree.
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
for r in $(seq 1 "$ROUNDS"); do
  a=$("$BIN" bench ranks "${SRC[@]}" --steps "$STEPS" --threads 2)
  b=$(mpi2 --balance time)
  c=$(mpi2 --balance count)
  echo "round $r:"
  echo "  $a"
  echo "$b" | sed 's/^/  /'
  echo "$c" | sed 's/^/  /'
  ra=$(echo "$a" | rate); rb=$(echo "$b" | rate); rc=$(echo "$c" | rate)
  python3 -c "print(f'  ratio (2 ranks x 1) / (1 rank x 2 threads): slabs by speed {$rb / $ra:.3f}, by count {$rc / $ra:.3f}')"
done
