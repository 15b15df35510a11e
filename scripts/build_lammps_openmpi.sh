#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-2.0-or-later
# Build a LAMMPS 4Feb2025 (Debian trixie's source package) against Debian's
# Open MPI, plus the hidem plugin for it, into .lammps-openmpi/ (git-ignored):
#   .lammps-openmpi/bin/lmp                   the MPI LAMMPS (shared liblammps)
#   .lammps-openmpi/plugins/hidemplugin.so    the plugin built against that tree
# Use:  LAMMPS_PLUGIN_PATH=.lammps-openmpi/plugins \
#         mpirun --allow-run-as-root -np 2 .lammps-openmpi/bin/lmp -in deck
# Idempotent: each step is skipped when its result is already there; the
# plugin step is an incremental CMake build (a no-op when nothing changed).
# Environment: JOBS (default 2), LAMMPS_OPENMPI_PREFIX (default <repo>/.lammps-openmpi),
#              HIDEM_NATIVE (default ON).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PREFIX="${LAMMPS_OPENMPI_PREFIX:-$REPO/.lammps-openmpi}"
JOBS="${JOBS:-2}"
NATIVE="${HIDEM_NATIVE:-ON}"
DEB_VERSION="20250204+dfsg.1-2"          # trixie's lammps, upstream 4Feb2025
ORIG="lammps_20250204+dfsg.1.orig.tar.xz"
SRC_LIST="/etc/apt/sources.list.d/pyhidem-trixie-src.sources"
DL="$PREFIX/download"
SRCTREE="$PREFIX/src/lammps"             # the unpacked tree (has cmake/ and src/)
BUILD="$PREFIX/build"
PBUILD="$PREFIX/plugin-build"

TAG=lammps-openmpi
# shellcheck source=common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

# --- 1. tools: cmake, a C++ compiler, Open MPI (compiler wrapper + mpirun), xz
need_pkgs=()
command -v cmake  >/dev/null 2>&1 || need_pkgs+=(cmake)
command -v g++    >/dev/null 2>&1 || need_pkgs+=(g++)
command -v make   >/dev/null 2>&1 || need_pkgs+=(make)
command -v xz     >/dev/null 2>&1 || need_pkgs+=(xz-utils)
[ -x /usr/bin/mpicxx.openmpi ] || need_pkgs+=(libopenmpi-dev)
[ -x /usr/bin/mpirun.openmpi ] || need_pkgs+=(openmpi-bin)
if [ "${#need_pkgs[@]}" -gt 0 ]; then
  say "installing ${need_pkgs[*]} (apt-get)"
  command -v apt-get >/dev/null 2>&1 || die "apt-get not found: install ${need_pkgs[*]} by hand"
  as_root apt-get update -qq || die "apt-get update failed"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_pkgs[@]}" \
    || die "apt-get install ${need_pkgs[*]} failed"
fi
# use Open MPI explicitly, whatever mpicxx/mpirun the alternatives point at
MPICXX=/usr/bin/mpicxx.openmpi
MPIRUN=/usr/bin/mpirun.openmpi
[ -x "$MPICXX" ] || die "$MPICXX missing (apt-get install libopenmpi-dev)"
[ -x "$MPIRUN" ] || die "$MPIRUN missing (apt-get install openmpi-bin)"

mkdir -p "$PREFIX"

# --- 2. the source: Debian's .orig.tar.xz of lammps 20250204+dfsg.1
if [ ! -f "$SRCTREE/cmake/CMakeLists.txt" ]; then
  if [ ! -f "$DL/$ORIG" ]; then
    command -v apt-get >/dev/null 2>&1 || die "apt-get not found; put $ORIG into $DL by hand"
    if ! grep -rqs "trixie" /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null \
       || ! grep -rqs "deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null; then
      say "adding a deb-src entry for trixie: $SRC_LIST"
      printf '%s\n' "Types: deb-src" "URIs: http://deb.debian.org/debian" "Suites: trixie" \
        "Components: main" "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" \
        | as_root tee "$SRC_LIST" >/dev/null
    fi
    say "apt-get update"
    as_root apt-get update -qq || die "apt-get update failed (is deb.debian.org reachable?)"
    mkdir -p "$DL"
    say "apt-get source --download-only lammps=$DEB_VERSION"
    # the .dsc check may complain; the .orig.tar.xz is what we need
    ( cd "$DL" && apt-get source --download-only "lammps=$DEB_VERSION" ) \
      || say "apt-get source reported an error; checking for the tarball anyway"
    [ -f "$DL/$ORIG" ] || die "no $DL/$ORIG after apt-get source (is lammps=$DEB_VERSION served by the trixie deb-src entry?)"
  fi
  say "unpacking $ORIG"
  rm -rf "$PREFIX/src" && mkdir -p "$PREFIX/src/unpack"
  tar -C "$PREFIX/src/unpack" -xJf "$DL/$ORIG" || die "cannot unpack $DL/$ORIG"
  top="$(find "$PREFIX/src/unpack" -mindepth 2 -maxdepth 2 -name cmake -type d | head -n1)"
  [ -n "$top" ] || die "no cmake/ folder in $ORIG"
  mv "$(dirname "$top")" "$SRCTREE" && rm -rf "$PREFIX/src/unpack"
fi
grep -q 'LAMMPS_VERSION "4 Feb 2025"' "$SRCTREE/src/version.h" \
  || say "warning: $SRCTREE/src/version.h is not 4 Feb 2025"

# --- 3. LAMMPS itself
lmp_ok() {   # built, runs, and has the packages the plugin needs
  local h; h="$("$PREFIX/bin/lmp" -h 2>/dev/null)" || return 1
  for p in BPM PLUGIN MOLECULE GRANULAR EXTRA-FIX; do grep -qw -- "$p" <<<"$h" || return 1; done
}
if [ -x "$PREFIX/bin/lmp" ] && lmp_ok; then
  say "LAMMPS already built: $PREFIX/bin/lmp"
else
  say "configuring LAMMPS (Open MPI, shared, BPM PLUGIN MOLECULE GRANULAR EXTRA-FIX)"
  cmake -S "$SRCTREE/cmake" -B "$BUILD" \
    -D CMAKE_BUILD_TYPE=Release \
    -D CMAKE_INSTALL_PREFIX="$PREFIX" \
    -D CMAKE_INSTALL_LIBDIR=lib \
    -D CMAKE_INSTALL_RPATH="$PREFIX/lib" \
    -D CMAKE_CXX_COMPILER=g++ \
    -D MPI_CXX_COMPILER="$MPICXX" \
    -D MPIEXEC_EXECUTABLE="$MPIRUN" \
    -D BUILD_MPI=on -D BUILD_OMP=off -D BUILD_SHARED_LIBS=on \
    -D BUILD_TOOLS=off -D BUILD_DOC=off -D LAMMPS_EXCEPTIONS=on \
    -D WITH_JPEG=off -D WITH_PNG=off -D WITH_FFMPEG=off -D WITH_CURL=off \
    -D PKG_BPM=on -D PKG_PLUGIN=on -D PKG_MOLECULE=on -D PKG_GRANULAR=on -D PKG_EXTRA-FIX=on \
    > "$PREFIX/cmake-lammps.log" 2>&1 || { tail -n 30 "$PREFIX/cmake-lammps.log"; die "LAMMPS configure failed (log: $PREFIX/cmake-lammps.log)"; }
  say "building LAMMPS with $JOBS jobs (3.5-7.5 min measured on 2 cores; log: $PREFIX/build-lammps.log)"
  cmake --build "$BUILD" -j "$JOBS" > "$PREFIX/build-lammps.log" 2>&1 \
    || { tail -n 40 "$PREFIX/build-lammps.log"; die "LAMMPS build failed (log: $PREFIX/build-lammps.log)"; }
  cmake --install "$BUILD" > "$PREFIX/install-lammps.log" 2>&1 \
    || { tail -n 20 "$PREFIX/install-lammps.log"; die "LAMMPS install failed"; }
  [ -x "$PREFIX/bin/lmp" ] || die "no $PREFIX/bin/lmp after the install"
fi

# --- 4. the plugin, against that tree's headers and Open MPI
say "building hidemplugin against $SRCTREE/src"
cmake -S "$REPO/lammps-plugin" -B "$PBUILD" \
  -D LAMMPS_SOURCE_DIR="$SRCTREE/src" -D HIDEM_NATIVE="$NATIVE" \
  -D CMAKE_CXX_COMPILER=g++ -D MPI_CXX_COMPILER="$MPICXX" \
  -D CMAKE_CXX_FLAGS="-DOMPI_SKIP_MPICXX=1" \
  > "$PREFIX/cmake-plugin.log" 2>&1 || { tail -n 30 "$PREFIX/cmake-plugin.log"; die "plugin configure failed (log: $PREFIX/cmake-plugin.log)"; }
cmake --build "$PBUILD" -j "$JOBS" > "$PREFIX/build-plugin.log" 2>&1 \
  || { tail -n 40 "$PREFIX/build-plugin.log"; die "plugin build failed (log: $PREFIX/build-plugin.log)"; }
mkdir -p "$PREFIX/plugins"
cp -f "$PBUILD/hidemplugin.so" "$PREFIX/plugins/hidemplugin.so.tmp"
mv -f "$PREFIX/plugins/hidemplugin.so.tmp" "$PREFIX/plugins/hidemplugin.so"

# --- 5. smoke test: the plugin loads and registers its styles under Open MPI
deck="$(mktemp -d)"; trap 'rm -rf "$deck"' EXIT
printf 'plugin list\n' > "$deck/in.smoke"
out="$(cd "$deck" && LAMMPS_PLUGIN_PATH="$PREFIX/plugins" "$MPIRUN" --allow-run-as-root --oversubscribe \
        -np 2 "$PREFIX/bin/lmp" -nocite -log none -in in.smoke 2>&1)" \
  || { echo "$out"; die "smoke run of $PREFIX/bin/lmp under mpirun failed"; }
echo "$out" | grep -q "hidem/beam" || { echo "$out"; die "the plugin did not register bond_style hidem/beam"; }
echo "$out" | grep -q "buoyancy"   || { echo "$out"; die "the plugin did not register fix buoyancy"; }
say "ok: $PREFIX/bin/lmp + $PREFIX/plugins/hidemplugin.so"
