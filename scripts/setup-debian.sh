#!/bin/sh
# Installs the Debian 12 packages cylcast needs to build, render and test.
# Quick when everything is already there: apt is only called for missing packages.
set -eu

packages="build-essential cmake pkg-config
  mesa-vulkan-drivers libvulkan-dev libvulkan-volk-dev vulkan-validationlayers glslang-tools
  libglm-dev libstb-dev nlohmann-json3-dev libcli11-dev googletest libgtest-dev"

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
