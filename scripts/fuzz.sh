#!/usr/bin/env bash
# Builds the fuzz targets with libFuzzer (Clang, ASan, UBSan) and runs each
# for a given time. Usage:
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default: 60, every target)
#   PERCAS_FUZZ_BUILD=DIR   build directory (default: build-fuzz)
#   PERCAS_FUZZ_RUNS=N      stop each target after N executions instead (a long run: 1000000)
#   PERCAS_FUZZ_NO_BUILD=1  use the build as it is: runs of different targets side by side,
#                           one per core (scripts/fuzz.sh 600 pcd & scripts/fuzz.sh 600 obj)
# Targets: pcd rgbd pipeline semantic_map scene_import obj model_library frame_json attribute_blob.
# The corpus grows in DIR/fuzz-corpus/<target> between runs; a crash, leak,
# timeout (30 s) or input using more than 2 GB is written to
# DIR/fuzz-artifacts/ and the script fails. Replay one with
#   DIR/bin/percas_fuzz_<target> DIR/fuzz-artifacts/<file>
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=(pcd rgbd pipeline semantic_map scene_import obj model_library frame_json attribute_blob)
fi
build_dir=${PERCAS_FUZZ_BUILD:-build-fuzz}

runs=${PERCAS_FUZZ_RUNS:-}
limit=(-max_total_time="$seconds")
[[ -n $runs ]] && limit=(-runs="$runs")

if ! command -v clang++ >/dev/null || ! clang++ -fsanitize=fuzzer -x c++ - -o /dev/null >/dev/null 2>&1 \
    <<<'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }'; then
  echo "fuzz: needs Clang with libFuzzer: apt-get install clang libclang-rt-14-dev" >&2
  exit 2
fi
if [[ -z ${PERCAS_FUZZ_NO_BUILD:-} ]]; then
  CC=clang CXX=clang++ scripts/configure.sh "$build_dir" -DPERCAS_FUZZ=ON \
    -DPERCAS_BUILD_TESTS=OFF -DPERCAS_BUILD_BENCHMARKS=OFF >/dev/null
  # (percas_fuzz_pipeline depends on the shipped plugins it validates against.)
  cmake --build "$build_dir" -j "$(nproc)" --target percas_fuzz_seeds $(printf 'percas_fuzz_%s ' "${targets[@]}")
fi

# PCL and OpenCV are not instrumented; leaks inside them are not ours.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
export PERCAS_PLUGIN_PATH=
seeds="$build_dir/fuzz-seeds"
if [[ -z ${PERCAS_FUZZ_NO_BUILD:-} || ! -d $seeds ]]; then
  rm -rf "$seeds"
  "$build_dir/bin/percas_fuzz_seeds" "$seeds" .
fi
mkdir -p "$build_dir/fuzz-artifacts"
status=0
for t in "${targets[@]}"; do
  corpus="$build_dir/fuzz-corpus/$t"
  mkdir -p "$corpus"
  log="$build_dir/fuzz-artifacts/$t.log"
  echo "fuzz: $t for $([[ -n $runs ]] && echo "$runs executions" || echo "$seconds s"); log $log"
  start=$(date +%s)
  if ! "$build_dir/bin/percas_fuzz_$t" "$corpus" "$seeds/$t" "${limit[@]}" -timeout=30 \
      -rss_limit_mb=2048 -max_len=1048576 -print_final_stats=1 \
      -artifact_prefix="$build_dir/fuzz-artifacts/$t-" >"$log" 2>&1; then
    echo "fuzz: $t FAILED:"
    grep -E "ERROR|SUMMARY|Test unit written|percas error without" "$log" | head -10 || tail -20 "$log"
    status=1
  fi
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | awk '{s += $1} END {print s + 0}')
  peak=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | sort -n | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1)
  echo "fuzz: $t: ${executed} executions in $(( $(date +%s) - start )) s, peak ${peak:-?} MB, ${cov:-cov: ?}," \
       "corpus $(ls "$corpus" | wc -l) files"
done
exit $status
