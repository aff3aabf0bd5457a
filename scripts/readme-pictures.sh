#!/bin/sh
# Renders the README's pictures from real data that Debian packages ship:
#   docs/protein.png  E. coli heat-labile enterotoxin IIb (PDB 1TII, from pymol-data),
#                     looking down the five-fold axis of its B pentamer;
#   docs/neuron.png   a reconstructed pyramidal cell (NEURON's demo pyramid.nrn, traced
#                     by Pat McAllister), converted to SWC by scripts/neuron_to_swc.py;
#   docs/tractogram.png  scenes/bundles.tck, 1000 synthetic streamlines in 24 bundles
#                     (bench/make_tractogram.py), coloured by direction.
# Installs the packages it needs when they are missing, builds cylcast when
# build/cylcast is missing, and prints every command it runs.
# Usage: scripts/readme-pictures.sh   (from anywhere; it works in the repository root)
set -eu

cd "$(dirname "$0")/.."

# Print a command, then run it.
run() {
  echo "+ $*"
  "$@"
}

# Debian packages: pymol-data has 1tii.pdb; neuron has pyramid.nrn; python3-neuron lets
# the converter run it. apt is only called for the ones not installed.
missing=""
for p in pymol-data neuron python3-neuron; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing="$missing $p"
done
if [ -n "$missing" ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  run $sudo apt-get update -q </dev/null
  # shellcheck disable=SC2086  # the list is meant to split into words
  run $sudo apt-get install -y -q --no-install-recommends $missing </dev/null
fi

# Build cylcast if it is not built yet (an existing build is used as it is).
if [ ! -x build/cylcast ]; then
  run cmake -S . -B build
  run cmake --build build -j"$(nproc)"
fi

# NEURON's Python module is Debian's, for Debian's python3: name it, so that another
# python3 earlier on PATH (a virtual environment, pyenv) is not picked.
run /usr/bin/python3 scripts/neuron_to_swc.py /usr/share/nrn/demo/pyramid.nrn -o build/pyramid.swc

# Both at 960x720 on the CPU backend: it needs no Vulkan device and gives the same bytes
# on every machine. Framing is automatic; --view orbits the eye (AZIMUTH,ELEVATION).
mkdir -p docs
# The protein: eye on the B pentamer's five-fold axis (computed from the five B chains'
# centroids), the A subunit behind it; the pentamer reads as a five-petalled ring.
run build/cylcast render /usr/share/pymol/data/demo/1tii.pdb --view 76,-15 \
  --width 960 --height 720 --backend cpu -o docs/protein.png
# The neuron: face on, in the plane it was traced in (its depth is 150 um against 380 um
# across), apical dendrite up. 16 samples a pixel: its dendrites are under a pixel wide.
run build/cylcast render build/pyramid.swc --view 0,0 \
  --width 960 --height 720 --spp 16 --backend cpu -o docs/neuron.png

# The tractogram: from above and behind, an even sample of 400 streamlines, thicker
# than the default radius so that each reads at 720 pixels.
run build/cylcast render scenes/bundles.tck --view 20,-55 --streamline-radius 0.4 \
  --max-streamlines 400 --width 720 --height 540 --backend cpu -o docs/tractogram.png

# README pictures should stay small (under about 400 KB each).
for f in docs/protein.png docs/neuron.png docs/tractogram.png; do
  echo "$f: $(wc -c <"$f") bytes"
done
