#!/usr/bin/env bash
# Installs every Debian 12 package percas needs to build, test and benchmark.
# Idempotent: when everything is present it only runs dpkg-query (and npm
# nothing).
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
  libbson-dev libmongoc-dev libsqlite3-dev
  # the Prolog knowledge base (PERCAS_WITH_PROLOG): libswipl, SWI-Prolog.h
  swi-prolog-core
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # an independent BSON decoder (PyMongo's) that checks `percas memory export`
  python3-bson
  # percas serve: the HTTP server (header-only, MIT); its browser test loads
  # the page in headless Chromium; xmllint checks the report is well-formed
  libcpp-httplib-dev chromium fonts-dejavu-core libxml2-utils
)

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The MongoDB-wire test server (CongoDB) is an npm package: Node.js and npm
# from Debian unless a Node.js with npm is already installed.
if ! command -v npm >/dev/null 2>&1; then
  echo "install-deps: installing nodejs npm"
  $SUDO apt-get install -y -q --no-install-recommends nodejs npm
fi
congodb="$(dirname "$0")/../tools/congodb"
if [[ ! -d "$congodb/node_modules/@push.rocks/smartmongo" ]]; then
  echo "install-deps: installing CongoDB (npm ci in tools/congodb)"
  (cd "$congodb" && npm ci --no-audit --no-fund --loglevel=error)
fi
