#!/usr/bin/env bash
# Installs every Debian 12 package percas needs to build, test and benchmark.
# Idempotent: when everything is present it only runs dpkg-query and exits.
# Called by the README and by .ci/run, so both install exactly the same set.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config ccache
  # core framework
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libspdlog-dev libfmt-dev libtbb-dev
  # point clouds and images
  libpcl-dev libopencv-dev
  # perceptual memory: BSON documents, the embedded SQLite store
  libbson-dev libsqlite3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # an independent BSON decoder (PyMongo's) that checks `percas memory export`
  python3-bson
)

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
