#!/usr/bin/env bash
# Builds (scripts/setup.sh) and runs every benchmark on one thread, each figure
# beside its baseline from the same run. Writes build/bench-results.json
# ([{"name", "value", "unit", "baseline"?, "ratio"?}]) and prints the table.
# Extra arguments go to Google Benchmark (e.g. --benchmark_filter=BM_Render).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh > /dev/null
build/bin/law_bench --benchmark_color=false --results=build/bench-results.json "$@"
echo
echo "== build/bench-results.json"
cat build/bench-results.json
