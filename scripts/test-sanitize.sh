#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (gcc, -O1), built into
# build-asan/ with ccache.
#   scripts/test-sanitize.sh           every test (builds everything: LibTorch's TUs are slow)
#   scripts/test-sanitize.sh --short   only the tests labelled sanitize-short, building only
#                                      their binaries (target law_sanitize_short; what CI runs)
# Any ASan report (overflow, use-after-free, alloc-dealloc mismatch, leak) or UBSan report
# fails the test that hit it. LibTorch, Cyclone DDS, Embree and the other Debian libraries
# are not instrumented but run as they are, leak check included: no test needs an
# exception (docs/RELIABILITY.md, "Fuzzing and sanitizers").
set -euo pipefail
cd "$(dirname "$0")/.."
short=0
[ "${1:-}" = "--short" ] && { short=1; shift; }
BUILD="${ASAN_BUILD_DIR:-$PWD/build-asan}"
export CCACHE_DIR="${CCACHE_DIR:-$PWD/.cache/ccache}"
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
JOBS="${JOBS:-2}"
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
if [ ! -f "$BUILD/build.ninja" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DCMAKE_C_FLAGS="$SAN" -DCMAKE_CXX_FLAGS="$SAN" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DLAW_BUILD_BENCH=OFF -DLAW_FUZZ_SECONDS=0 \
    -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache > "$BUILD.configure.log" 2>&1 \
    || { cat "$BUILD.configure.log"; exit 1; }
  rm -f "$BUILD.configure.log"
fi
start=$SECONDS
if [ $short -eq 1 ]; then
  cmake --build "$BUILD" -j "$JOBS" --target law_sanitize_short
else
  cmake --build "$BUILD" -j "$JOBS"
fi
echo "sanitize: built in $((SECONDS - start)) s"
# abort_on_error: a report ends the process with SIGABRT (ctest shows it as failed).
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cd "$BUILD"
start=$SECONDS
labels=()
[ $short -eq 1 ] && labels=(-L sanitize-short)
rc=0
ctest -j "$JOBS" --output-on-failure --timeout 1800 "${labels[@]}" "$@" || rc=$?
echo "sanitize: tests ran in $((SECONDS - start)) s"
exit $rc
