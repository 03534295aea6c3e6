#!/usr/bin/env bash
# Builds the Python package `granum` (crates/granum-py) from a fresh clone and
# runs its tests, with every install step here:
#
#   1. a virtual environment under the cargo target directory
#      ($CARGO_TARGET_DIR, else target/): <target>/python-venv
#   2. pip installs the pinned build and test tools (maturin, pytest, numpy,
#      abi3audit)
#   3. maturin builds the release wheel into <target>/wheels: one abi3 wheel
#      (CPython's stable ABI) for every CPython >= 3.11
#   4. abi3audit checks that the extension uses the stable ABI only
#   5. pip installs that wheel into the environment
#   6. pytest runs crates/granum-py/tests against the installed wheel
#
# Needs python3 (>= 3.11, with the venv module), a Rust toolchain and the
# package index. Environment: PYTHON (interpreter, default python3),
# CARGO_TARGET_DIR (target directory), PYTEST_ARGS (extra pytest arguments).
set -euo pipefail
cd "$(dirname "$0")/.."

MATURIN_VERSION=1.16.0
PYTEST_VERSION=9.2.0
NUMPY_VERSION=2.4.6
ABI3AUDIT_VERSION=0.0.26

PYTHON="${PYTHON:-python3}"
TARGET="${CARGO_TARGET_DIR:-$PWD/target}"
VENV="$TARGET/python-venv"
WHEELS="$TARGET/wheels"

step() { printf '\n== %s\n' "$*" >&2; }

step "virtual environment $VENV"
if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
PY="$VENV/bin/python"
"$PY" -c 'import sys; assert sys.version_info >= (3, 11), sys.version'

step "pip install maturin==$MATURIN_VERSION pytest==$PYTEST_VERSION numpy==$NUMPY_VERSION abi3audit==$ABI3AUDIT_VERSION"
"$PY" -m pip install --quiet --disable-pip-version-check \
    "maturin==$MATURIN_VERSION" "pytest==$PYTEST_VERSION" "numpy==$NUMPY_VERSION" \
    "abi3audit==$ABI3AUDIT_VERSION"

step "maturin build --release"
rm -f "$WHEELS"/granum-*.whl
t0=$(date +%s)
"$VENV/bin/maturin" build --release --interpreter "$PY" \
    --manifest-path crates/granum-py/Cargo.toml --out "$WHEELS"
t1=$(date +%s)
echo "wheel built in $((t1 - t0)) s" >&2

step "abi3audit: the extension uses CPython's stable ABI only"
"$VENV/bin/abi3audit" --strict --summary "$WHEELS"/granum-*-abi3-*.whl

step "pip install the wheel"
"$PY" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps \
    "$WHEELS"/granum-*.whl

step "pytest crates/granum-py/tests"
# run from the tests' directory so that `import granum` finds the installed
# wheel, not a source folder
t0=$(date +%s)
(cd crates/granum-py/tests && "$PY" -m pytest -q ${PYTEST_ARGS:-} .)
t1=$(date +%s)
echo "pytest ran in $((t1 - t0)) s" >&2
