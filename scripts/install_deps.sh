#!/usr/bin/env bash
# Installs the Debian packages vgc builds against, and only those missing. Safe to rerun.
set -euo pipefail

packages=(
  build-essential pkg-config libgtest-dev
  libeigen3-dev
  liborocos-kdl-dev liburdfdom-dev libtinyxml2-dev
  libfcl-dev libccd-dev
  coinor-libipopt-dev libsuitesparse-dev libblas-dev liblapack-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all Debian packages present"
  exit 0
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
echo "install_deps: installing ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
