#!/usr/bin/env bash
# Same set-up as scripts/setup.sh, the format check, then every test (unit, CLI)
# with ctest's summary.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/format.sh  # clang-format --dry-run -Werror with the repo's .clang-format
cd build
ctest -j "${JOBS:-2}" --output-on-failure --timeout 600
