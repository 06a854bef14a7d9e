#!/usr/bin/env bash
# Builds (scripts/setup.sh) and runs every benchmark on one thread, each figure
# beside its baseline from the same run. Writes build/bench-results.json
# ([{"name", "value", "unit", "baseline"?, "ratio"?}]) and prints the table.
# Extra arguments go to Google Benchmark (e.g. --benchmark_filter=BM_Render).
# Then batched evaluation against the per-episode path (scripts/bench-eval.sh;
# BENCH_EVAL=0 skips it), and the service benchmarks (scripts/bench-service.sh: DDS ingest, collection,
# weight broadcast, memory; a few minutes), merged into the same file;
# BENCH_SERVICE=0 skips them; BENCH_OLD=DIR (a built checkout of an earlier
# commit) adds their comparison with DIR's binaries, side by side.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh > /dev/null
build/bin/law_bench --benchmark_color=false --results=build/bench-results.json "$@"
# merge FILE: FILE's figures into build/bench-results.json (replacing those of the same name).
merge() {
  python3 - build/bench-results.json "$1" <<'PY'
import json, sys
main, extra = (json.load(open(p)) for p in sys.argv[1:])
names = {e["name"] for e in extra}
json.dump([e for e in main if e["name"] not in names] + extra, open(sys.argv[1], "w"), indent=2)
open(sys.argv[1], "a").write("\n")
PY
}
# The allocator (common/allocator/allocator.h): the training benchmarks again with
# jemalloc and its options as law and law-learner link them (law_bench
# keeps glibc's malloc, so that its memory benchmark can trim the heap), each
# figure against glibc's from the run above.
JEMALLOC="$(pkg-config --variable=libdir jemalloc 2>/dev/null || true)/libjemalloc.so.2"
if [ -e "$JEMALLOC" ]; then
  echo
  echo "== training with jemalloc (LD_PRELOAD) against glibc malloc (above)"
  MALLOC_CONF=dirty_decay_ms:-1,muzzy_decay_ms:-1 LD_PRELOAD="$JEMALLOC" build/bin/law_bench --benchmark_color=false \
    --benchmark_filter='^BM_TrainPhase/batch:16/threads:2/frozen:1|^BM_TrainFeatureCache' \
    --results=build/bench-jemalloc.json
  python3 - build/bench-results.json build/bench-jemalloc.json <<'PY'
import json, sys
main, je = (json.load(open(p)) for p in sys.argv[1:])
glibc = {e["name"]: e["value"] for e in main}
out = []
for e in je:
    if e["name"] in glibc and glibc[e["name"]] > 0:
        out.append({"name": e["name"] + "_jemalloc", "value": e["value"], "unit": e["unit"],
                    "baseline": glibc[e["name"]], "ratio": e["value"] / glibc[e["name"]]})
json.dump(out, open(sys.argv[2], "w"), indent=2)
PY
  merge build/bench-jemalloc.json
fi
if [ "${BENCH_EVAL:-1}" != 0 ]; then
  echo
  echo "== evaluation: batched against per-episode (scripts/bench-eval.sh)"
  scripts/bench-eval.sh build/bench-eval.json
  merge build/bench-eval.json
fi
if [ "${BENCH_SERVICE:-1}" != 0 ]; then
  echo
  echo "== service benchmarks (scripts/bench-service.sh)"
  scripts/bench-service.sh build/bench-service.json
  merge build/bench-service.json
fi
echo
echo "== build/bench-results.json"
cat build/bench-results.json
