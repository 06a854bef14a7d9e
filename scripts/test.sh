#!/usr/bin/env bash
# Same set-up as scripts/setup.sh, then every test (unit, CLI) with ctest's summary.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd build
ctest -j "${JOBS:-2}" --output-on-failure --timeout 600
