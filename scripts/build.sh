#!/usr/bin/env bash
# Configures and builds ans into build/ (Release). Used by demo.sh and test.sh.
# TARGETS="ans" builds only those targets (the demo needs no tests); extra arguments go to the configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
targets=()
for t in ${TARGETS:-}; do targets+=(--target "$t"); done
cmake --build build -j"$JOBS" "${targets[@]}"
