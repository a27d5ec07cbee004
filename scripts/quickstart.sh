#!/usr/bin/env bash
# From a fresh Debian 12 machine to a pipeline run: installs the packages,
# builds percas, writes a small example scene and runs the tabletop pipeline
# on it (synthetic frames with ground truth in example-scene/truth/). Results: example-scene/results.jsonl and example-scene/masks/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/configure.sh build
cmake --build build -j "$(nproc)"
build/bin/percas synth --out example-scene --frames 3 --seed 1
build/bin/percas run pipelines/tabletop.yaml --input example-scene/pcd \
  --output example-scene/results.jsonl --masks example-scene/masks
echo "results: example-scene/results.jsonl ($(wc -l < example-scene/results.jsonl) frames, one JSON object per line; see docs/output.md)"
echo "ground truth: example-scene/truth/, masks: example-scene/masks/"
