#!/bin/sh
# Installs the Debian 12 packages cylcast needs to build and render (the README's
# first command): the command, the library and the Python module.
#   --test   also what the README's test command needs: googletest, gdb, clang-14 for
#            the fuzzers and the sanitizers' runtime, the validation layer, Open MPI for
#            cylcast-mpi and its tests, the data files tests read, Embree 3 for the
#            benchmark's Embree program (built with the tests, so it keeps compiling);
#   --mpi    also Open MPI, for a build with -DCYLCAST_MPI=ON;
#   --bench  what --test installs and the peers that bench/peers.py runs (POV-Ray,
#            Tachyon, and GNU time for each child's peak memory).
# Quick when everything is already there: apt is only called for missing packages.
set -eu

# gemmi-dev (with tao-pegtl-dev) and zlib1g-dev read molecules; libhdf5-dev reads and
# writes the HDF5 cylinder table (import/hdf5.h); libhwy-dev (Highway) vectorizes the CPU's
# walk of the BVH. glslang-tools compiles the shader and
# spirv-tools' spirv-opt takes the dead code out of its plain build (CMakeLists.txt);
# mesa-vulkan-drivers is lavapipe, Vulkan on a machine with no GPU.
# pybind11-dev, python3-dev and python3-numpy build the Python module.
user="build-essential cmake pkg-config
  mesa-vulkan-drivers libvulkan-dev libvulkan-volk-dev glslang-tools spirv-tools
  libglm-dev libstb-dev libdeflate-dev nlohmann-json3-dev libsimdjson-dev libcli11-dev
  gemmi-dev tao-pegtl-dev zlib1g-dev libhdf5-dev libhwy-dev
  pybind11-dev python3-dev python3-numpy"
# Open MPI's development package brings gfortran with it: not for every user.
mpi="libopenmpi-dev openmpi-bin"
# clang-14 and libclang-rt-14-dev (libFuzzer and the sanitizers) are for scripts/fuzz.sh;
# gdb is for tests/cli_test.cpp, which stops cylcast at a chosen system call to interrupt
# it there; vulkan-validationlayers checks every Vulkan call of the tests.
# pymol-data holds the real PDB files tests read, and libavogadro-data the real crystals
# (COD's coreCIF files in /usr/share/avogadro2/crystals); python3-pytest runs the Python tests,
# python3-h5py writes an HDF5 table in them, and python3-nibabel writes and reads the
# tractograms they check the .tck and .trk readers against.
test="gdb googletest libgtest-dev clang-14 libclang-rt-14-dev vulkan-validationlayers libembree-dev
  pymol-data libavogadro-data python3-pytest python3-h5py python3-nibabel $mpi"
bench="$test povray tachyon time"

packages="$user"
for option in "$@"; do
  case "$option" in
    --test) packages="$packages $test" ;;
    --mpi) packages="$packages $mpi" ;;
    --bench) packages="$packages $bench" ;;
    *) echo "setup-debian: unknown option $option (--test, --mpi or --bench)" >&2; exit 2 ;;
  esac
done

missing=""
for p in $packages; do
  case " $missing " in *" $p "*) continue ;; esac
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
