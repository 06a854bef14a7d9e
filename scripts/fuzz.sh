#!/usr/bin/env bash
# libFuzzer targets of the readers of untrusted bytes (tests/fuzz): the trajectory record
# decoder, the trajectory store's reader, the VLN-CE dataset reader, the scene loader,
# and the samples the learner and `law top` read off the wire (the in-place trajectory
# parser, the actor and learner status and the evaluation result through Cyclone's
# deserialiser), each followed by the input contract (common/wire/contract.h). The build
# also runs clang's thread-safety analysis (-Werror=thread-safety) over the annotated locks.
#   scripts/fuzz.sh [SECONDS] [TARGET...]   build build-fuzz/, run each target SECONDS (20)
#   scripts/fuzz.sh --build                 only build
#   scripts/fuzz.sh --no-build SECONDS T    only run (ctest: the build is its own test)
#   scripts/fuzz.sh --seeds                 rewrite tests/fuzz/corpus/*/seed-* (law_fuzz_seeds)
#   scripts/fuzz.sh --merge [TARGET...]     minimise the inputs found so far into tests/fuzz/corpus
# TARGET: trajectory store dataset scene trajectory_sample actor_status eval_result learner_status control weights ack (default: all). build-fuzz/ is a clang build
# (-DLAW_FUZZ=ON: ASan, UBSan, libFuzzer) of only the libraries the targets need. A run
# reads tests/fuzz/corpus/TARGET and keeps what it finds in build-fuzz/corpus/TARGET
# (the repo's corpus changes only with --merge); any crash, leak, UB report, or input
# slower than 10 s fails it, and the input is saved as build-fuzz/artifacts/TARGET-*.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD="${FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
ALL=(trajectory store dataset scene trajectory_sample actor_status eval_result learner_status control weights ack)

build() {
  export CCACHE_DIR="${CCACHE_DIR:-$ROOT/.cache/ccache}"
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$ROOT}"
  if [ ! -f "$BUILD/build.ninja" ]; then
    cmake -S . -B "$BUILD" -G Ninja -DLAW_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
      -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache > "$BUILD.configure.log" 2>&1 \
      || { cat "$BUILD.configure.log"; exit 1; }
    rm -f "$BUILD.configure.log"
  fi
  cmake --build "$BUILD" -j "${JOBS:-2}"
}

run() {  # run TARGET SECONDS
  local t=$1 secs=$2
  local bin="$BUILD/bin/law_fuzz_$t" work="$BUILD/corpus/$t" log="$BUILD/logs/$t.log"
  [ -x "$bin" ] || { echo "fuzz: $bin not built (scripts/fuzz.sh --build)"; exit 1; }
  mkdir -p "$work" "$BUILD/artifacts" "$BUILD/logs"
  local dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  local start=$SECONDS rc=0
  # New inputs go to the first directory (build-fuzz's); the repo's corpus is only read.
  local TIMEFORMAT='%U %S'
  { time ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}" \
      UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
      "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$BUILD/artifacts/$t-" "${dict[@]}" "$work" "tests/fuzz/corpus/$t" > "$log" 2>&1 || rc=$?; } \
    2> "$BUILD/logs/$t.time"
  local runs rate
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $t FAILED after $((SECONDS - start)) s (exit $rc); the end of $log:"
    tail -n 60 "$log"
    ls -1 "$BUILD"/artifacts/"$t"-* 2>/dev/null | sed 's/^/fuzz: input: /'
    return 1
  fi
  local cov cpu
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+/[0-9]+[a-zA-Z]*' "$log" | tail -1)
  cpu=$(awk '{ printf "%.0f", $1 + $2 }' "$BUILD/logs/$t.time")
  echo "fuzz: $t ok: ${runs:-?} inputs in $((SECONDS - start)) s (${rate:-?} exec/s; ${cpu} s of CPU), $cov" \
    "(repo corpus $(ls "tests/fuzz/corpus/$t" | wc -l) files)"
}

merge() {  # merge TARGET: the inputs that add coverage, minimised, into the repo corpus
  local t=$1 bin="$BUILD/bin/law_fuzz_$t"
  mkdir -p "$BUILD/corpus/$t"
  "$bin" -merge=1 -rss_limit_mb=2048 "tests/fuzz/corpus/$t" "$BUILD/corpus/$t" > "$BUILD/logs/$t.merge.log" 2>&1 \
    || { tail -n 30 "$BUILD/logs/$t.merge.log"; exit 1; }
  echo "fuzz: $t corpus: $(ls "tests/fuzz/corpus/$t" | wc -l) files, $(du -sk "tests/fuzz/corpus/$t" | cut -f1) KiB"
}

case "${1:-}" in
  --build) build; exit 0 ;;
  --seeds) build; "$BUILD/bin/law_fuzz_seeds" tests/fuzz/corpus; exit 0 ;;
  --merge)
    shift
    build
    targets=("$@")
    [ ${#targets[@]} -gt 0 ] || targets=("${ALL[@]}")
    for t in "${targets[@]}"; do merge "$t"; done
    exit 0
    ;;
  --no-build) shift ;;
  *) build ;;
esac
SECS="${1:-20}"
[[ "$SECS" =~ ^[0-9]+$ ]] || { echo "fuzz: SECONDS must be a number, got '$SECS'"; exit 2; }
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${ALL[@]}")
failed=0
for t in "${targets[@]}"; do
  [[ " ${ALL[*]} " == *" $t "* ]] || { echo "fuzz: unknown target '$t' (${ALL[*]})"; exit 2; }
  run "$t" "$SECS" || failed=1
done
exit $failed
