#!/usr/bin/env bash
# The engine's results are bit-identical across thread counts and code paths
# only while every product and sum is rounded on its own: a fused
# multiply-add (one rounding for a*b+c) in a kernel changes the last bits.
# Rust never fuses on its own; this check fails when the source asks for it
# (mul_add, FMA intrinsics) or when the built binary holds an FMA instruction
# inside an engine or coarse-graining function.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
if grep -rnE '\bmul_add\b|_mm(256|512)?_f(n)?m(add|sub)' crates/granum-dem/src crates/granum-cg/src; then
    echo "check-no-fma: fused multiply-add asked for in the source (above)" >&2
    status=1
fi
bin=${1:-target/release/granum}
if [ ! -x "$bin" ]; then
    cargo build --release -p granum
fi
hits=$(objdump -d -C --no-show-raw-insn "$bin" | awk '
    /^[0-9a-f]+ <.*>:$/ { fn = $0; ours = (fn ~ /granum_(dem|cg)::/) }
    ours && /\tv?f(n)?m(add|sub)[0-9]*[ps][sd]/ { print fn; print }')
if [ -n "$hits" ]; then
    echo "$hits" | head -20 >&2
    echo "check-no-fma: FMA instructions in engine or CG functions of $bin (above)" >&2
    status=1
fi
[ $status -eq 0 ] && echo "check-no-fma: no fused multiply-add in granum_dem / granum_cg"
exit $status
