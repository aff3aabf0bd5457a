#!/bin/sh
# Installs the Debian 12 packages cylcast needs to build, render and test, Embree 3
# for the benchmark's Embree program (built with the rest, so it keeps compiling),
# and with --bench the peers that bench/peers.py runs (POV-Ray, Tachyon, and GNU time
# for each child's peak memory).
# Quick when everything is already there: apt is only called for missing packages.
set -eu

# clang-14 and libclang-rt-14-dev (libFuzzer and the sanitizers) are for scripts/fuzz.sh;
# gemmi-dev (with tao-pegtl-dev) and zlib1g-dev read molecules; pymol-data holds the real PDB files tests read,
# and libavogadro-data the real crystals (COD's coreCIF files in /usr/share/avogadro2/crystals) they read.
# spirv-tools' spirv-opt takes the dead code out of the plain shader (CMakeLists.txt).
# gdb is for tests/cli_test.cpp, which stops cylcast at a chosen system call to interrupt it there.
# pybind11-dev, python3-dev and python3-numpy build the Python module; python3-pytest runs its tests.
# libhdf5-dev reads and writes the HDF5 cylinder table (import/hdf5.h); python3-h5py writes one in the Python tests.
packages="build-essential cmake pkg-config gdb
  mesa-vulkan-drivers libvulkan-dev libvulkan-volk-dev vulkan-validationlayers glslang-tools spirv-tools
  libglm-dev libstb-dev libdeflate-dev nlohmann-json3-dev libsimdjson-dev libcli11-dev googletest libgtest-dev
  clang-14 libclang-rt-14-dev libembree-dev
  gemmi-dev tao-pegtl-dev zlib1g-dev pymol-data libavogadro-data
  pybind11-dev python3-dev python3-numpy python3-pytest libopenmpi-dev openmpi-bin libhdf5-dev python3-h5py"
# With --bench, also the peers that only bench/peers.py runs.
if [ "${1:-}" = "--bench" ]; then packages="$packages povray tachyon time"; fi

missing=""
for p in $packages; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing="$missing $p"
done
[ -z "$missing" ] && exit 0

echo "setup-debian: installing$missing" >&2
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
# shellcheck disable=SC2086  # the list is meant to split into words
$sudo apt-get install -y -q --no-install-recommends $missing </dev/null
