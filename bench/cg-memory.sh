#!/usr/bin/env bash
# Peak memory and frame rate of `granum cg` on a large LAMMPS dump.
#
# LAMMPS runs the reference cell (in.cgdump, full contact law) and writes a
# frame every EVERY steps until the particle and contact dumps together
# exceed SIZE_GB; `granum cg` then coarse-grains every frame, under
# /usr/bin/time -v for the peak resident memory. The readers stream frames,
# so the peak must stay near that of one frame, whatever the file size.
#
# Usage: bench/cg-memory.sh [SIZE_GB (default 2)] [EVERY (default 10)]
# Needs lmp (scripts/install-lammps.sh) and a release build of granum.
# Environment: WORK (scratch directory, default a temporary one; needs about
# SIZE_GB of free space), GRANUM (the binary, default target/release/granum).
set -euo pipefail
cd "$(dirname "$0")/.."

SIZE_GB="${1:-2}"
EVERY="${2:-10}"
GRANUM="${GRANUM:-$PWD/target/release/granum}"
LMP="${GRANUM_LMP:-$(command -v lmp || true)}"
[ -x "$LMP" ] || { echo "cg-memory: no lmp on PATH (scripts/install-lammps.sh)" >&2; exit 2; }
[ -x "$GRANUM" ] || { echo "cg-memory: build granum first (cargo build --release)" >&2; exit 2; }
WORK="${WORK:-$(mktemp -d)}"
mkdir -p "$WORK"
cp bench/lammps/in.cgdump bench/lammps/settled.data "$WORK/"

# frames needed: about 18 MB per frame for this cell (measured on the first)
probe() {
    (cd "$WORK" && OMP_NUM_THREADS=1 "$LMP" -in in.cgdump -screen none -log probe.log \
        -var model full -var nsteps "$EVERY" -var every "$EVERY" -var out probe)
    cat "$WORK/probe.atoms" "$WORK/probe.contacts" | wc -c
}
two_frames=$(probe)
per_frame=$((two_frames / 2))
frames=$(python3 -c "import math; print(math.ceil($SIZE_GB * 2**30 / $per_frame))")
nsteps=$(((frames - 1) * EVERY))
echo "cg-memory: ${per_frame} bytes per frame, ${frames} frames (${nsteps} steps, every ${EVERY})" >&2

t0=$(date +%s.%N)
(cd "$WORK" && OMP_NUM_THREADS=1 "$LMP" -in in.cgdump -screen none -log big.log \
    -var model full -var nsteps "$nsteps" -var every "$EVERY" -var out big)
t1=$(date +%s.%N)
bytes=$(cat "$WORK/big.atoms" "$WORK/big.contacts" | wc -c)
echo "cg-memory: LAMMPS wrote $bytes bytes in $(python3 -c "print(round($t1 - $t0, 1))") s" >&2

cat > "$WORK/map.toml" <<'EOF'
[time]
dt = 0.001
[particles]
fixed_types = [2]
[contacts.lammps]
ids = "ids"
pair = "pl"
values = ["fx", "fy", "fz", "p1", "p2", "p3", "p5", "p6", "p7", "p9"]
EOF

/usr/bin/time -v "$GRANUM" cg --lammps "$WORK/big.atoms" "$WORK/big.contacts" \
    --mapping "$WORK/map.toml" --window 0 1e9 --blocks 4 --out "$WORK/cg" \
    2> "$WORK/cg.err"
grep -E "coarse-grained|frames/s|grid" "$WORK/cg.err" >&2 || true
rss_kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$WORK/cg.err")
wall=$(awk '/Elapsed \(wall clock\)/ {print $NF}' "$WORK/cg.err")
echo "cg-memory: dump ${bytes} bytes ($(python3 -c "print(round($bytes / 2**30, 2))") GiB), ${frames} frames; granum cg peak RSS ${rss_kb} kB ($(python3 -c "print(round($rss_kb / 1024, 1))") MiB), wall ${wall}"
