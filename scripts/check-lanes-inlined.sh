#!/usr/bin/env bash
# The lane kernels run their lane operations with the target features of
# the function that holds them (AVX2, AVX-512F). An operation reached through
# a closure or helper the compiler did not inline is compiled without them
# and runs as a call, several times slower (docs/performance-log.md, row 35).
# The pair search's AVX2 distance tests (row 48) are held to the same rule.
# This check fails when a lane kernel of the built binary calls anything but
# the panic paths and libc's memory functions: every lane helper must be
# inlined. Calls through the GOT are resolved to the function they reach.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/granum}
if [ ! -x "$bin" ]; then
    cargo build --release -p granum
fi
python3 - "$bin" <<'PY'
import re, subprocess, sys
binary = sys.argv[1]
run = lambda *a: subprocess.run(a, capture_output=True, text=True, check=True).stdout
# symbol of every address, and what each GOT slot points to
names = {}
for line in run("nm", "-C", binary).splitlines():
    parts = line.split(None, 2)
    if len(parts) == 3 and parts[1] in ("t", "T", "w", "W"):
        names[int(parts[0], 16)] = parts[2]
got = {}
for line in run("readelf", "-rW", binary).splitlines():
    f = line.split()
    if len(f) >= 4 and f[2] == "R_X86_64_RELATIVE":
        got[int(f[0], 16)] = int(f[3], 16)
    elif len(f) >= 5 and f[2] in ("R_X86_64_GLOB_DAT", "R_X86_64_JUMP_SLOT"):
        got[int(f[0], 16)] = f[4]
allowed = re.compile(r"panic|unwrap_failed|expect_failed|slice_.*fail|index_order|len_mismatch|"
                     r"assert_failed|alloc|memcpy|memset|memmove")
kernel = re.compile(r"^[0-9a-f]+ <(granum_dem::sim::lanes::lanes_range_(avx2|avx512|plain)[^>]*"
                    r"|granum_dem::neighbor::Cells::pairs_avx2)>:$")
fn, kernels, bad = None, 0, []
for line in run("objdump", "-d", "-C", "--no-show-raw-insn", binary).splitlines():
    if re.match(r"^[0-9a-f]+ <.*>:$", line):
        m = kernel.match(line)
        fn = m.group(1) if m else None
        kernels += bool(m)
        continue
    if fn is None or "\tcall" not in line:
        continue
    direct = re.search(r"call +[0-9a-f]+ <(.*)>", line)
    if direct:
        target = direct.group(1)
    else:
        slot = re.search(r"# ([0-9a-f]+)", line)
        t = got.get(int(slot.group(1), 16)) if slot else None
        target = names.get(t, hex(t)) if isinstance(t, int) else (t or line.strip())
    if not allowed.search(target):
        bad.append(f"{fn}: calls {target}")
if kernels == 0:
    sys.exit(f"check-lanes-inlined: no lane kernel found in {binary}")
if bad:
    print("\n".join(sorted(set(bad))[:20]), file=sys.stderr)
    sys.exit(f"check-lanes-inlined: the lane kernels of {binary} call helpers that were not inlined (above)")
print(f"check-lanes-inlined: {kernels} lane kernel(s), every lane operation inlined")
PY
