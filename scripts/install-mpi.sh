#!/usr/bin/env bash
# Installs Open MPI and what the `mpi` crate needs to build against it
# (Debian's libopenmpi-dev, openmpi-bin, and libclang-dev for its bindings)
# when `mpicc`, `mpirun` or libclang are missing; does nothing when all are
# there. Used by scripts/mpi-test.sh and by `cargo build -p granum --features
# mpi`. Needs root or sudo for apt-get.
set -euo pipefail

have_clang() {
    ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 \
        || ls /usr/lib/x86_64-linux-gnu/libclang*.so* >/dev/null 2>&1 \
        || ls /usr/lib/aarch64-linux-gnu/libclang*.so* >/dev/null 2>&1
}

if command -v mpicc >/dev/null 2>&1 && command -v mpirun >/dev/null 2>&1 && have_clang; then
    echo "install-mpi: Open MPI is already installed: $(mpirun --version 2>/dev/null | head -1)" >&2
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "install-mpi: Open MPI (or libclang) is missing and apt-get is not available; install libopenmpi-dev, openmpi-bin and libclang-dev by hand" >&2
    exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "install-mpi: needs root (or sudo) to run apt-get" >&2
        exit 1
    fi
fi

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq libopenmpi-dev openmpi-bin libclang-dev

if ! command -v mpirun >/dev/null 2>&1; then
    echo "install-mpi: the packages are installed but mpirun is not on PATH" >&2
    exit 1
fi
echo "install-mpi: installed $(mpirun --version 2>/dev/null | head -1)" >&2
