#!/usr/bin/env bash
# Builds ferro on the GPU machine (Ubuntu 24.04, nvcc, no VTK, no toml++, no network) in
# build-dev/ and runs the tests, the gpu label included (slow ones excluded).
#   scripts/device_build.sh               build and test
#   scripts/device_build.sh --build-only  build only
# toml++ comes from .deps/ (made here by scripts/fetch_deps.sh, carried to the machine).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

build_only=0
case ${1:-} in
  "") ;;
  --build-only | --no-test | build) build_only=1 ;;
  *)
    echo "device_build.sh: unknown argument '$1' (usage: $0 [--build-only])" >&2
    exit 2
    ;;
esac

if [[ ! -f .deps/usr/include/toml++/toml.h ]]; then
  echo "device_build.sh: .deps/usr/include/toml++/toml.h missing: run scripts/fetch_deps.sh on" \
    "the dev machine and carry .deps" >&2
  exit 1
fi

nvidia-smi -L || echo "device_build.sh: nvidia-smi -L failed (no GPU visible?)"

cmake -S . -B build-dev -DCMAKE_BUILD_TYPE=Release -DFERRO_VTK=OFF -DFERRO_CUDA=ON \
  -DFERRO_GIT_REV="${GIT_REV:-}" \
  -DCMAKE_CUDA_ARCHITECTURES=90
# FERRO_TARGETS (e.g. "ferro ferro_gpu_tests") builds only those: a GPU call's time is scarce.
cmake --build build-dev -j16 ${FERRO_TARGETS:+--target $FERRO_TARGETS}

if ((build_only)); then
  echo "device_build.sh: built build-dev/ (no tests run)"
  exit 0
fi
ctest --test-dir build-dev --output-on-failure -j8 -LE slow
