#!/usr/bin/env bash
# Installs every build and run dependency of ans from Debian 12 packages. Idempotent, non-interactive.
# `--runtime`: only what a built `ans` binary loads (the docker image's final stage).
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build pkg-config git
  libembree-dev libtbb-dev libassimp-dev libeigen3-dev
  libopencv-dev
  libsuitesparse-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools libssl-dev
  libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  # calib: user-defined motion effects (expressions over covariates and fitted parameters).
  libmuparser-dev
  zlib1g-dev iproute2
  chromium
  # tests/dds/cyclone: a client of a second DDS vendor (Eclipse Cyclone DDS, C types from its idlc).
  cyclonedds-dev cyclonedds-tools
  # tests/slurm: a one-node Slurm (slurmctld, slurmd, sbatch) with munge, for scripts/slurm/ans-train.sbatch.
  slurm-wlm munge
  # scripts/fuzz.sh: clang with libFuzzer and the sanitizer runtimes, llvm-symbolizer for their reports.
  clang libclang-rt-14-dev llvm-14
  libtorch-dev
  # trainer/distributed: the Gloo headers that LibTorch's c10d ProcessGroupGloo needs (libgloo0 comes with libtorch).
  libgloo-dev
  # OpenBLAS on libgomp (LibTorch's OpenMP pool, so no thread oversubscription) instead of the reference BLAS that
  # libtorch-dev pulls in: LibTorch's Linear layers and transposed convolutions go through BLAS sgemm
  # (docs/BENCHMARKS.md "Training throughput").
  libopenblas0-openmp
)
if [ "${1:-}" = "--runtime" ]; then
  # The libraries `ans` links (readelf -d NEEDED, mapped with dpkg -S), the BLAS above, and fastdds-tools for
  # `fastdds discovery` / `fastdds shm clean`.
  PKGS=(
    libembree3-3 libtbb12 libassimp5
    libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-videoio406
    libfastrtps2.9 libfastcdr1 fastdds-tools
    libtorch1.13 libopenblas0-openmp libmuparser2v5
  )
fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
