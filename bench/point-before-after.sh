#!/usr/bin/env bash
# A paper point's wall time with an older granum and with this tree's, in one
# sitting on the same machine, so that the ratio holds however busy it is.
#
#   bench/point-before-after.sh [OLD_COMMIT] [SHEAR_TIME] [MU]
#
# OLD_COMMIT (default 9a4853f, the first commit whose paper preset runs every
# stage) is built in a temporary worktree beside this tree's release build.
# Both binaries run the paper preset with friction MU (default 0.5,1,0: B_1)
# and the shear cut to SHEAR_TIME (default 200; the CG window then holds the
# last n_blocks samples), in three layouts (OLD_BIN=path skips the old build and
# uses that binary):
#
#   old, two points side by side on one thread each (what the study did);
#   new, the same;
#   new, one point on two threads.
#
# For every run it prints the pour time (walls and fill, until stage_fill.bin
# is written), the whole time, and the full point projected from them:
# pour + shear x (4000 / SHEAR_TIME). The first SHEAR_TIME of shear is not
# steady shear, but it is the same for both binaries. ROUNDS=N (default 1)
# repeats the old pair and the new two-thread point N - 1 more times,
# alternating their order, and prints the ratio of each round; at the end,
# the state digests of all runs (all equal when the binaries agree bit for
# bit).
set -euo pipefail
old=${1:-9a4853f}
shear=${2:-200}
mu=${3:-0.5,1,0}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'git -C "$root" worktree remove --force "$work/old" >/dev/null 2>&1 || true' EXIT

if [ -z "${OLD_BIN:-}" ]; then
    git -C "$root" worktree add -f --detach "$work/old" "$old" >/dev/null
    (cd "$work/old" && cargo build --release -q -p granum)
    OLD_BIN="$work/old/target/release/granum"
fi
(cd "$root" && cargo build --release -q -p granum)
old_bin=$OLD_BIN
new_bin="$root/target/release/granum"

# one scenario for both, from the old binary's paper preset (the new one reads it)
"$old_bin" preset paper > "$work/paper.toml"
python3 - "$work/paper.toml" "$shear" <<'EOF'
import re, sys
path, shear = sys.argv[1], float(sys.argv[2])
s = open(path).read()
def value(key):
    m = re.findall(rf"(?m)^{key}\s*=\s*([0-9.eE+-]+)", s)
    if len(m) != 1:
        sys.exit(f"{path}: expected one {key} key")
    return float(m[0])
start = max(0.0, shear - value("n_blocks") * value("sample_every"))
s, n1 = re.subn(r"(?m)^shear_time\s*=.*$", f"shear_time = {shear}", s)
s, n2 = re.subn(r"(?m)^window_start\s*=.*$", f"window_start = {start}", s)
if n1 != 1 or n2 != 1:
    sys.exit(f"{path}: expected one shear_time and one window_start key")
open(path, "w").write(s)
EOF

# run BIN DIR THREADS: prints "pour_s total_s" when done
run() {
    local bin=$1 dir=$2 threads=$3 t0 tp=""
    t0=$(date +%s.%N)
    "$bin" run "$work/paper.toml" --mu "$mu" --threads "$threads" --out "$dir" \
        > "$dir.log" 2>&1 &
    local pid=$!
    while kill -0 "$pid" 2>/dev/null; do
        if [ -z "$tp" ] && [ -f "$dir/stage_fill.bin" ]; then tp=$(date +%s.%N); fi
        sleep 0.5
    done
    if ! wait "$pid"; then
        echo "$bin run failed:" >&2
        tail -5 "$dir.log" >&2
        return 1
    fi
    local t1
    t1=$(date +%s.%N)
    python3 -c "print(f'{$tp - $t0:.1f} {$t1 - $t0:.1f}')"
}

# report LABEL POUR TOTAL FILE: prints the line; writes the projected full
# point (pour + shear x 4000 / SHEAR_TIME, seconds) to FILE
report() {
    python3 - "$1" "$2" "$3" "$shear" "$4" <<'EOF'
import sys
label, pour, total, shear = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
full = pour + (total - pour) * 4000.0 / shear
print(f"{label:<34} pour {pour:7.1f} s  whole {total:7.1f} s  full point (projected) {full / 60:6.1f} min")
open(sys.argv[5], "w").write(f"{full}\n")
EOF
}

# layout NAME ROUND: runs one layout and prints its lines; leaves the
# projected full point (seconds; a pair's mean) in $work/NAME-ROUND.full
layout() {
    local name=$1 tag="$1-$2" bin=$old_bin
    case $name in
    old-pair | new-pair)
        [ "$name" = new-pair ] && bin=$new_bin
        run "$bin" "$work/$tag-a" 1 > "$work/$tag-a.t" &
        run "$bin" "$work/$tag-b" 1 > "$work/$tag-b.t" &
        wait
        [ -s "$work/$tag-a.t" ] && [ -s "$work/$tag-b.t" ] || exit 1
        local pa ta pb tb
        read -r pa ta < "$work/$tag-a.t"
        read -r pb tb < "$work/$tag-b.t"
        report "$name (1 thread each), point a" "$pa" "$ta" "$work/$tag-a.full"
        report "$name (1 thread each), point b" "$pb" "$tb" "$work/$tag-b.full"
        python3 -c "print(($(cat "$work/$tag-a.full") + $(cat "$work/$tag-b.full")) / 2)" \
            > "$work/$tag.full"
        ;;
    new-2threads)
        local p t
        read -r p t < <(run "$new_bin" "$work/$tag" 2)
        report "new, one point on 2 threads" "$p" "$t" "$work/$tag.full"
        ;;
    esac
}

# ROUNDS=N repeats the comparison: round 1 runs the three layouts, each
# later round the old pair and the new point on two threads (in alternating
# order), so that every ratio compares runs made minutes apart on a host
# whose speed drifts.
rounds=${ROUNDS:-1}
echo "old $old vs new $(git -C "$root" rev-parse --short HEAD), mu $mu, shear to t = $shear"
for r in $(seq "$rounds"); do
    echo "round $r of $rounds, $(date -u +%H:%M) UTC"
    if [ "$r" = 1 ]; then
        order="old-pair new-pair new-2threads"
    elif [ $((r % 2)) = 0 ]; then
        order="new-2threads old-pair"
    else
        order="old-pair new-2threads"
    fi
    for name in $order; do
        layout "$name" "$r"
    done
    python3 -c "o, n = $(cat "$work/old-pair-$r.full"), $(cat "$work/new-2threads-$r.full"); print(f'round $r: old pair {o / 60:.1f} min per point, new on 2 threads {n / 60:.1f} min, x{o / n:.2f}')"
done
echo "state digests (one line: every run ended in the same state):"
grep -rho '"state_digest": *"[0-9a-f]*"' "$work" | sort | uniq -c
