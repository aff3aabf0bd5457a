#!/bin/sh
# Installs what `cmake --build build` built: the cylcast command, libcylcast.so with its
# headers and CMake package, and the Python module (a build with -DCYLCAST_PYTHON=ON),
# under PREFIX, by default /usr/local, where Debian's python3 and CMake look; with sudo
# where the prefix needs root.
#   scripts/install.sh [PREFIX]
set -eu
cd "$(dirname "$0")/.."
prefix="${1:-/usr/local}"
sudo=""
[ "$(id -u)" -eq 0 ] || [ -w "$prefix" ] || sudo="sudo"
$sudo cmake --install build --prefix "$prefix"
# A new shared library in a folder the loader already searches is found once its
# cache knows it.
if [ "$prefix" = /usr/local ] && [ -x /sbin/ldconfig ]; then $sudo /sbin/ldconfig; fi
