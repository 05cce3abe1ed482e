#!/usr/bin/env bash
# Installs the dependencies, builds ans and runs every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
# Tests use distinct DDS domain ids, so they run in parallel.
# Idle OpenMP threads sleep instead of spinning: ctest runs tests in parallel on few cores (common/process.h).
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
ctest --test-dir build --output-on-failure -j"${JOBS:-$(nproc)}" "$@"
