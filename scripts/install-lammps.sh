#!/usr/bin/env bash
# Installs LAMMPS (Debian's `lammps` package, binary `lmp`) when `lmp` is not
# on PATH; does nothing when it is. Used by the cross-code coarse-graining
# test (crates/granum-ingest/tests/lammps_cross_code.rs) and by
# bench/compare-lammps.sh. Needs root or sudo for apt-get.
set -euo pipefail

if command -v lmp >/dev/null 2>&1; then
    echo "install-lammps: lmp is already installed: $(command -v lmp)" >&2
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "install-lammps: lmp is missing and apt-get is not available; install LAMMPS by hand" >&2
    exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "install-lammps: needs root (or sudo) to run apt-get" >&2
        exit 1
    fi
fi

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq lammps

if ! command -v lmp >/dev/null 2>&1; then
    echo "install-lammps: the lammps package is installed but lmp is not on PATH" >&2
    exit 1
fi
echo "install-lammps: installed $(command -v lmp)" >&2
