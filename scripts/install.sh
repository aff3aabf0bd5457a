#!/bin/sh
# Installs what `cmake --build build` built: the cylcast command, libcylcast.so with its
# headers and CMake package, and the Python module (a build with -DCYLCAST_PYTHON=ON),
# under PREFIX, by default /usr/local, where Debian's python3 and CMake look; with sudo
# where the prefix needs root. CYLCAST_BUILD names another build folder than build/.
#   scripts/install.sh [PREFIX]
set -eu
cd "$(dirname "$0")/.."
prefix="${1:-/usr/local}"
build="${CYLCAST_BUILD:-build}"
sudo=""
[ "$(id -u)" -eq 0 ] || [ -w "$prefix" ] || sudo="sudo"
$sudo cmake --install "$build" --prefix "$prefix"
# A new shared library in a folder the loader already searches is found once its
# cache knows it.
if [ "$prefix" = /usr/local ] && [ -x /sbin/ldconfig ]; then $sudo /sbin/ldconfig; fi

# The module is built for one interpreter (Debian's /usr/bin/python3 unless told
# otherwise); a python3 first on PATH may be another (conda, pyenv, a virtual
# environment), which does not look where it went: say how to reach it.
cached() { sed -n "s/^$1:[A-Z]*=//p" "$build/CMakeCache.txt"; }
packages=$(cached CYLCAST_PYTHON_INSTALL_DIR)
[ -n "$packages" ] && [ -f "$build/python/cylcast/__init__.py" ] || exit 0
built_for=$(cached Python3_EXECUTABLE)
site="$prefix/$packages"
if python3 -c "import cylcast" >/dev/null 2>&1; then exit 0; fi
version=$("$built_for" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
on_path=$(command -v python3 || echo "not found")
echo "install.sh: python3 on PATH ($on_path) cannot import cylcast, which is built for $built_for" \
     "(Python $version) and installed in $site." >&2
if [ "$prefix" = /usr/local ]; then
  echo "install.sh: use $built_for, or set PYTHONPATH=$site for another Python $version with numpy." >&2
else
  echo "install.sh: set PYTHONPATH=$site for $built_for or another Python $version with numpy." >&2
fi
