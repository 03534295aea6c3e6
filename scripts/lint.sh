#!/usr/bin/env bash
# The gates CI runs besides the tests: formatting, clippy with warnings
# denied, the API docs with warnings denied, a build at the declared minimum
# Rust version, the no-fused-multiply-add check of the kernels, the check
# that their lane operations are inlined and the check that no two files of a
# crate import each other.
set -euo pipefail
cd "$(dirname "$0")/.."
step() { echo "== lint: $*" >&2; }

step "no two files of a crate import each other"
scripts/check-import-cycles.py

step "cargo fmt --check"
cargo fmt --all --check

step "cargo clippy (warnings denied)"
cargo clippy --workspace --all-targets --quiet -- -D warnings

step "cargo doc (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

# The minimum Rust version the workspace declares; the build must work there.
msrv=$(sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml)
have=$(rustc --version | awk '{print $2}')
step "minimum Rust version $msrv (toolchain here: $have)"
if [ "$have" = "$msrv" ] || [ "$have" = "$msrv.0" ]; then
    echo "the default toolchain is the declared minimum: the test build is the MSRV build" >&2
elif rustup toolchain list 2>/dev/null | grep -q "^$msrv"; then
    cargo "+$msrv" check --workspace --all-targets --quiet
else
    echo "lint: toolchain $msrv (the declared rust-version) is not installed; install it or raise rust-version" >&2
    exit 1
fi

step "no fused multiply-add in the kernels"
cargo build --release -p granum --quiet
scripts/check-no-fma.sh target/release/granum

step "every lane operation inlined in the lane kernels"
scripts/check-lanes-inlined.sh target/release/granum
