#!/usr/bin/env bash
# Starts or stops the MongoDB-wire test server (CongoDB, tools/congodb) on a
# loopback port for the MongoDB store tests. scripts/test.sh calls it, so the
# README's test command and CI start the same server.
#   scripts/test-mongodb.sh start PORT DIR   prints the URI; pid in DIR/congodb.pid
#   scripts/test-mongodb.sh stop DIR
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
action=${1:?start or stop}
case "$action" in
  start)
    port=${2:?port}
    dir=${3:?state directory}
    mkdir -p "$dir"
    if [[ ! -d "$here/tools/congodb/node_modules/@push.rocks/smartmongo" ]]; then
      echo "test-mongodb: installing CongoDB (npm ci in tools/congodb)" >&2
      (cd "$here/tools/congodb" && npm ci --no-audit --no-fund --loglevel=error >&2)
    fi
    (cd "$here/tools/congodb" && exec node server.mjs "$port") >"$dir/congodb.log" 2>&1 &
    echo $! >"$dir/congodb.pid"
    for _ in $(seq 1 100); do
      if grep -q "listening" "$dir/congodb.log" 2>/dev/null; then
        echo "mongodb://127.0.0.1:$port/percas_test"
        exit 0
      fi
      if ! kill -0 "$(cat "$dir/congodb.pid")" 2>/dev/null; then break; fi
      sleep 0.1
    done
    echo "test-mongodb: CongoDB did not start; its log:" >&2
    cat "$dir/congodb.log" >&2
    exit 1
    ;;
  stop)
    dir=${2:?state directory}
    if [[ -f "$dir/congodb.pid" ]]; then
      kill "$(cat "$dir/congodb.pid")" 2>/dev/null || true
      rm -f "$dir/congodb.pid"
    fi
    ;;
  *)
    echo "usage: $0 start PORT DIR | stop DIR" >&2
    exit 2
    ;;
esac
