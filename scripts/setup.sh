#!/usr/bin/env bash
# Install foamjam's Debian 12 build dependencies (idempotent: apt-get runs
# only when a package is missing) and build in Release into build/.
# Usage: scripts/setup.sh [--deps-only] [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
PKGS=(cmake g++ make pkg-config libeigen3-dev libfftw3-dev libhdf5-dev hdf5-tools
      nlohmann-json3-dev doctest-dev libcgal-dev libcli11-dev libopenmpi-dev openmpi-bin
      python3 python3-numpy python3-h5py python3-matplotlib python3-ase time)
deps_only=0
if [ "${1:-}" = "--deps-only" ]; then deps_only=1; shift; fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
[ $deps_only -eq 1 ] && exit 0
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DFOAMJAM_MPI=ON "$@" >/dev/null
cmake --build build -j"$(nproc)"
