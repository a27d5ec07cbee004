#!/usr/bin/env bash
# Refreshes the screenshots in docs/examples from the tests that take them
# (serve_test and pictures_cli_test, in headless Chromium). Run after a
# build: scripts/update-doc-screenshots.sh [BUILD_DIR]
set -euo pipefail
build="${1:-build}"
root="$(cd "$(dirname "$0")/.." && pwd)"
export PERCAS_PLUGIN_PATH=
"$build/bin/serve_test" --gtest_filter='*Browser*' >/dev/null
"$build/bin/pictures_cli_test" --gtest_filter='*HeadlessBrowser*' >/dev/null
for f in browser-scenes browser-scene browser-objects browser-object report; do
  cp "$build/docs-screenshots/$f.jpeg" "$root/docs/examples/$f.jpeg"
done
echo "docs/examples: screenshots updated"
