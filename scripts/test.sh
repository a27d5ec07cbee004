#!/usr/bin/env bash
# Configures, builds and runs every test: the command the README gives and
# .ci/run calls. Usage: scripts/test.sh [build-dir] (default: build)
#   PERCAS_SANITIZE=1 scripts/test.sh build-asan   runs them under ASan/UBSan
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
sanitize=${PERCAS_SANITIZE:-0}
jobs=${PERCAS_JOBS:-$(nproc)}

scripts/configure.sh "$build_dir"
cmake --build "$build_dir" -j "$jobs"
if [[ $sanitize == 1 ]]; then
  # PCL and OpenCV are not built with ASan; leaks inside them are not ours.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
fi
# The MongoDB store tests run against a real MongoDB-wire server (CongoDB)
# on a loopback port; PERCAS_TEST_MONGODB_URI points at another server instead.
if [[ -z "${PERCAS_TEST_MONGODB_URI:-}" ]]; then
  mongo_state="$build_dir/test-mongodb"
  mongo_port=${PERCAS_TEST_MONGODB_PORT:-$((27100 + RANDOM % 800))}
  PERCAS_TEST_MONGODB_URI=$(scripts/test-mongodb.sh start "$mongo_port" "$mongo_state")
  export PERCAS_TEST_MONGODB_URI
  export PERCAS_TEST_MONGODB_STATE="$mongo_state"
  trap 'scripts/test-mongodb.sh stop "$mongo_state"' EXIT
fi
ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure --timeout 600
# The benchmarks must keep running (short mode: figures only, no thresholds).
"$build_dir/bin/percas_bench_io" --benchmark_min_time=0.01 >/dev/null
"$build_dir/bin/percas_bench_memory" --benchmark_min_time=0.01 >/dev/null
"$build_dir/bin/percas_bench_tabletop" --scenes 3 --width 320 --height 240
"$build_dir/bin/percas_bench_graph_cut" --scenes 2 --width 320 --height 240 | tail -7
"$build_dir/bin/percas_bench_memory_cost" --frames 3 --rounds 1 --db "$build_dir/bench_memory_cost.db" | tail -4
"$build_dir/bin/percas_bench_identity" --sequences 1 --frames 8 --width 320 --height 240 2>/dev/null | tail -7
"$build_dir/bin/percas_bench_psorr" --scenes 2 --no-ycb | tail -9
"$build_dir/bin/percas_bench_real" --limit 3 --work "$build_dir/bench_real" | tail -3
"$build_dir/bin/percas_bench_async_latency" --frames 3 --work "$build_dir/bench_async_latency" | tail -3
echo "percas: all tests passed ($build_dir)"
