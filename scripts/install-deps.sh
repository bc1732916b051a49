#!/usr/bin/env bash
# Installs everything talus needs to build and test, from Debian packages.
# Idempotent and quiet when everything is already there.
# Usage: scripts/install-deps.sh [--bench]   (--bench adds the peer codes LAMMPS and LIGGGHTS)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libtomlplusplus-dev libcli11-dev libspdlog-dev libfmt-dev libeigen3-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgdal-dev
  libomp-dev
  libopenmpi-dev openmpi-bin  # talus calibrate across ranks (mpirun)
  chromium                    # test-only: opens talus report's HTML headless
  python3 python3-numpy python3-matplotlib python3-scipy  # scipy: test-only reference for the band-pass
  time
)
if [[ "${1:-}" == "--bench" ]]; then
  packages+=(lammps liggghts)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

sudo=""
[[ $(id -u) -ne 0 ]] && sudo="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
