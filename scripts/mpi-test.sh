#!/usr/bin/env bash
# The MPI build and its tests: installs Open MPI (scripts/install-mpi.sh),
# lints the `mpi` feature (clippy, warnings denied), then runs the tests of
# one cell over MPI processes under mpirun (crates/granum/tests/mpi.rs) and
# the decomposition's own tests with the MPI transport compiled in. Under
# CI=true a missing mpirun fails the tests instead of skipping them.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-mpi.sh
cargo clippy --release -p granum-dist -p granum --features granum/mpi,granum-dist/mpi --all-targets --quiet -- -D warnings
cargo test --release -p granum-dist --features mpi
# one at a time: each test runs ranks on every core (two at once oversubscribe
# the cores, and ranks that are descheduled make every rank wait)
cargo test --release -p granum --features mpi --test mpi -- --test-threads=1
