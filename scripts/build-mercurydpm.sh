#!/usr/bin/env bash
# Builds MercuryDPM (Release, serial: no MPI, no OpenMP) from a source tree,
# only the targets the cross-check needs (the kernel library and MercuryCG),
# then granum's own drivers in tools/mercurydpm/ against that library.
#
#   scripts/build-mercurydpm.sh SOURCE_TREE [BUILD_DIR]
#
# SOURCE_TREE is a checkout of MercuryDPM's public repository (any recent
# master; docs/results/mercurydpm/README.md names the commit we used). Its
# commit is taken from git when the tree is a checkout, else from the
# environment variable MERCURYDPM_COMMIT, else recorded as "unknown".
# BUILD_DIR defaults to target/mercurydpm. Afterwards BUILD_DIR holds
#   bin/MercuryCG            MercuryDPM's coarse-graining tool
#   bin/granum_contact       contact-level scenarios (tools/mercurydpm/contact.cpp)
#   bin/granum_cell          the split-bottom cell (tools/mercurydpm/cell.cpp)
#   build-info.txt           source commit, compiler, flags
# Install steps (Debian, as root): cmake, g++, gfortran (MercuryDPM's
# CMakeLists declares Fortran), make, python3 (its configure step needs it).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
src="${1:?usage: scripts/build-mercurydpm.sh SOURCE_TREE [BUILD_DIR]}"
src="$(cd "$src" && pwd)"
build="${2:-$here/target/mercurydpm}"
mkdir -p "$build"
build="$(cd "$build" && pwd)"
jobs="${JOBS:-$(nproc)}"

[ -f "$src/Kernel/Mercury3D.h" ] || {
    echo "build-mercurydpm: $src is not a MercuryDPM source tree (no Kernel/Mercury3D.h)" >&2
    exit 2
}

need=()
for tool in cmake g++ gfortran make python3; do
    command -v "$tool" >/dev/null || need+=("$tool")
done
if [ ${#need[@]} -gt 0 ]; then
    pkgs=()
    for t in "${need[@]}"; do
        case "$t" in g++) pkgs+=(g++) ;; *) pkgs+=("$t") ;; esac
    done
    if [ "$(id -u)" != 0 ]; then
        echo "build-mercurydpm: missing ${need[*]}; install (Debian): apt-get install ${pkgs[*]}" >&2
        exit 2
    fi
    echo "== installing ${pkgs[*]} (Debian)" >&2
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${pkgs[@]}"
fi

commit="${MERCURYDPM_COMMIT:-unknown}"
if git -C "$src" rev-parse HEAD >/dev/null 2>&1; then
    commit="$(git -C "$src" rev-parse HEAD)"
fi

echo "== configuring MercuryDPM $commit in $build/mercury (Release, serial)" >&2
cmake -S "$src" -B "$build/mercury" -DCMAKE_BUILD_TYPE=Release \
    -DMercuryDPM_USE_MPI=OFF -DMercuryDPM_USE_OpenMP=OFF \
    -DMercuryDPM_BUILD_USER_DIR=OFF >"$build/configure.log" 2>&1 || {
    tail -30 "$build/configure.log" >&2
    exit 1
}
echo "== building MercuryBase and MercuryCG ($jobs jobs)" >&2
make -C "$build/mercury" -j "$jobs" MercuryBase MercuryCG >"$build/make.log" 2>&1 || {
    tail -30 "$build/make.log" >&2
    exit 1
}
mkdir -p "$build/bin"
cp "$build/mercury/Drivers/MercuryCG/MercuryCG" "$build/bin/"

# granum's drivers: compiled with the kernel's own definitions and flags
flags="$build/mercury/Kernel/CMakeFiles/MercuryBase.dir/flags.make"
defs="$(sed -n 's/^CXX_DEFINES = //p' "$flags")"
cxxflags="$(sed -n 's/^CXX_FLAGS = //p' "$flags")"
libs=("$build/mercury/Kernel/libMercuryBase.a")
for l in "$build"/mercury/Kernel/Math/*.a; do [ -e "$l" ] && libs+=("$l"); done
# the system libraries MercuryDPM's own tools link (libdl, the Fortran runtime)
read -r -a syslibs <<<"$(tr ' ' '\n' <"$build/mercury/Drivers/MercuryCG/CMakeFiles/MercuryCG.dir/link.txt" | grep '^-l' | tr '\n' ' ')"
for d in "$here"/tools/mercurydpm/*.cpp; do
    [ -e "$d" ] || continue
    name="granum_$(basename "$d" .cpp)"
    echo "== compiling $name" >&2
    # shellcheck disable=SC2086
    g++ $cxxflags $defs -I"$src/Kernel" -I"$build/mercury/Kernel" \
        -o "$build/bin/$name" "$d" "${libs[@]}" "${libs[@]}" "${syslibs[@]}"
done

{
    echo "mercurydpm_source_commit = $commit"
    echo "compiler = $(g++ --version | head -1)"
    echo "cxx_flags = $cxxflags"
    echo "cxx_defines = $defs"
    echo "granum_commit = $(git -C "$here" rev-parse HEAD 2>/dev/null || echo unknown)"
} >"$build/build-info.txt"
echo "== done: $build/bin ($(ls "$build/bin" | tr '\n' ' '))" >&2
