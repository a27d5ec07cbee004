#!/usr/bin/env bash
# Configures a build directory the one way percas is built: by
# scripts/quickstart.sh, scripts/test.sh and .ci/run alike, so that running
# one after the other reuses the build instead of rebuilding everything.
# Usage: scripts/configure.sh [build-dir] (default: build)
#   PERCAS_SANITIZE=1   ASan/UBSan build (use another build directory)
#   extra arguments after the directory go to cmake (-DPERCAS_WITH_MONGODB=OFF)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
shift || true
sanitize=${PERCAS_SANITIZE:-0}
cmake -S . -B "$build_dir" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_UNITY_BUILD=ON \
  -DPERCAS_WERROR=ON \
  -DPERCAS_SANITIZE="$([[ $sanitize == 1 ]] && echo ON || echo OFF)" \
  "$@"
