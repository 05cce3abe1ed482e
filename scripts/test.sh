#!/usr/bin/env bash
# Installs the dependencies, builds ans and runs every test with ctest. Extra arguments go to ctest.
#   scripts/test.sh                  the Release build in build/ (CI)
#   scripts/test.sh --sanitize ...   ASan + UBSan, its own build folder build-asan/ (RelWithDebInfo, gcc)
#   scripts/test.sh --tsan ...       TSan in build-tsan/, the multi-threaded service tests by default
#                                    (DdsService, SimHost, the trainer's DDS intake); other -R ... to choose
# TARGETS="a_test b_test" (sanitizer modes) builds only those executables; pass a matching -R.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=release
case "${1:-}" in
  --sanitize) mode=asan; shift ;;
  --tsan) mode=tsan; shift ;;
esac
scripts/install-deps.sh
# Idle OpenMP threads sleep instead of spinning: ctest runs tests in parallel on few cores (common/process.h).
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
if [ "$mode" = release ]; then
  scripts/build.sh
  # Tests use distinct DDS domain ids, so they run in parallel.
  ctest --test-dir build --output-on-failure -j"${JOBS:-$(nproc)}" "$@"
  exit
fi

dir=build-$mode
if [ "$mode" = asan ]; then
  flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  # LibTorch and Fast DDS are not built with ASan: their allocators' leaks at exit are not ours to chase here.
  # Debian's Fast DDS 2.9 frees what its StatisticsReaderImpl / StatisticsWriterImpl constructors allocate with a
  # smaller sized delete in ~RTPSReader / ~RTPSWriter, all inside libfastrtps, whenever an endpoint is deleted:
  # new_delete_type_mismatch would abort every DDS test there (docs/RELIABILITY.md). Every other check stays on.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1:new_delete_type_mismatch=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
else
  flags="-fsanitize=thread -fno-omit-frame-pointer"
  export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/tsan.supp}
  [ $# -gt 0 ] || set -- -R 'DdsService|SimHost|TrainerRun|TrainerDds|Intake'
fi
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DANS_BUILD_BENCHMARKS=OFF -DANS_TEST_TIMEOUT_SCALE=5 \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" >/dev/null
targets=()
for t in ${TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$dir" -j"${JOBS:-$(nproc)}" "${targets[@]}"
if [ "$mode" = tsan ]; then
  # Debian's oneTBB is not built with TSan: the hand-off of a split parallel_for range (inlined from its headers
  # into our code) synchronises inside libtbb, where TSan cannot see it, and reads as a race. On one CPU TBB starts
  # no workers, so its loops run on the calling thread; our own threads (DDS listeners, SimHost, the trainer's
  # intake) still interleave and are checked.
  exec taskset -c 0 ctest --test-dir "$dir" --output-on-failure -j"${JOBS:-$(nproc)}" "$@"
fi
ctest --test-dir "$dir" --output-on-failure -j"${JOBS:-$(nproc)}" "$@"
