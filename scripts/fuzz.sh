#!/usr/bin/env bash
# Coverage-guided fuzzing of every parser of outside input (tests/fuzz, docs/RELIABILITY.md "Fuzzing"): builds the
# libFuzzer targets with clang under ASan + UBSan in their own build folder, runs each for SECONDS (default 60) on
# its seeds (tests/fuzz/corpus/NAME and the target's built-in ones) and prints one line per target: execs,
# coverage, corpus, crashes. Crashes, hangs (> 20 s per input) and leaks are saved under OUT/artifacts; the exit
# status is non-zero if any target has one. Replay one: BUILD/tests/fuzz/NAME OUT/artifacts/NAME-crash-...
# Built without LibTorch (its 1.13 headers do not compile with clang 14 in C++20): trainer_intake_fuzz stops at the
# wire decoding here; ctest's build (gcc) runs it through the learner too.
# Knobs: FUZZ_BUILD=build-fuzz OUT=out/fuzz TARGETS="calib_log_fuzz ..." (default: all) JOBS=2
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_EACH=${1:-60}
BUILD=${FUZZ_BUILD:-build-fuzz}
OUT=${OUT:-out/fuzz}
JOBS=${JOBS:-2}

scripts/install-deps.sh >/dev/null
if [ ! -f "$BUILD/build.ninja" ]; then
  flags="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DANS_FUZZ=ON \
    -DANS_BUILD_BENCHMARKS=OFF -DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
ninja -C "$BUILD" -j "$JOBS" fuzzers >/dev/null
targets=${TARGETS:-$(cd "$BUILD/tests/fuzz" && ls -- *_fuzz)}

mkdir -p "$OUT/artifacts"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0}
failed=0
for name in $targets; do
  corpus="$OUT/corpus/$name"
  mkdir -p "$corpus"
  seeds=()
  [ -d "tests/fuzz/corpus/$name" ] && seeds+=("tests/fuzz/corpus/$name")
  rm -f "$OUT/artifacts/$name-"*
  rc=0
  ANS_FUZZ_SEEDS_DIR="$corpus" "$BUILD/tests/fuzz/$name" -max_total_time="$SECONDS_EACH" -timeout=20 \
    -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix="$OUT/artifacts/$name-" "$corpus" "${seeds[@]}" \
    >"$OUT/$name.log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$OUT/$name.log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$OUT/$name.log" | tail -1 | cut -d' ' -f2)
  units=$(find "$corpus" -type f | wc -l)
  crashes=$(find "$OUT/artifacts" -name "$name-*" -type f | wc -l)
  if [ "$rc" -ne 0 ] && [ "$crashes" -eq 0 ]; then crashes=1; fi  # died without an artifact (e.g. out of memory)
  printf 'fuzz %-22s %10s execs  cov %6s  corpus %5s  crashes %s\n' "$name" "${execs:-?}" "${cov:-?}" "$units" \
    "$crashes"
  if [ "$crashes" -ne 0 ]; then
    failed=1
    grep -m1 -E 'ERROR: |runtime error|deadly signal|timeout' "$OUT/$name.log" | sed 's/^/     /' || true
  fi
done
[ "$failed" -eq 0 ] || { echo "fuzz: crashes above; logs and inputs in $OUT" >&2; exit 1; }
echo "fuzz: no crashes ($SECONDS_EACH s per target; logs in $OUT)"
