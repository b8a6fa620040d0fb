#!/usr/bin/env bash
# Bootstrap (packages + build), then the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
ctest --test-dir "${HJARL_BUILD_DIR:-build}" --output-on-failure -j "${JOBS:-$(nproc)}" "$@"
