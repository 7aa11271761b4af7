#!/usr/bin/env bash
# Installs the Debian 12 packages kickscope builds with, if any is missing. Needs root (or sudo).
set -euo pipefail
# cairo, giflib and the DejaVu font draw the frames of `kickscope render`; matplotlib draws the plots.
# The test suite's checks open the XDMF files in ParaView (python3-paraview's pvpython, with python3-h5py
# for the HDF5 side) and report.html in headless Chromium (chromium).
packages=(g++ cmake make pkg-config libeigen3-dev libhdf5-dev libfmt-dev libspdlog-dev nlohmann-json3-dev
          catch2 libcli11-dev libxxhash-dev libopenmpi-dev openmpi-bin libcairo2-dev libgif-dev
          fonts-dejavu-core python3-matplotlib python3-paraview python3-h5py chromium)
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
