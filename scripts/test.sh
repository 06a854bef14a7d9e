#!/usr/bin/env bash
# Same set-up as scripts/setup.sh, the format check, then every test (unit, CLI)
# with ctest's summary, then the LibTorch-free tests again under ASan + UBSan
# (scripts/test-sanitize.sh --short: ~5.5 min on 2 cores with a cold ccache;
# LAW_SKIP_SANITIZE=1 skips it). Fails if either run fails.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/format.sh  # clang-format --dry-run -Werror with the repo's .clang-format
rc=0
(cd build && ctest -j "${JOBS:-2}" --output-on-failure --timeout 600) || rc=$?
if [ "${LAW_SKIP_SANITIZE:-0}" != 1 ]; then
  echo "test: the sanitize-short tests under ASan + UBSan (build-asan/)"
  scripts/test-sanitize.sh --short || rc=$?
fi
exit $rc
