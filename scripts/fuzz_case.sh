#!/usr/bin/env bash
# Fuzzes the case-file parser with libFuzzer (clang, ASan + UBSan).
#   scripts/fuzz_case.sh [SECONDS]   (default 60; CI runs a short one, docs/fuzzing.md the long one)
# Builds build-fuzz/ (CUDA, VTK, HDF5 off), seeds from cases/ and tests/bad_cases/, and keeps
# the corpus in build-fuzz/corpus. A crash leaves crash-* files in build-fuzz/ and exits nonzero.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
secs=${1:-60}
cmake -S . -B build-fuzz -DFERRO_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DFERRO_CUDA=OFF -DFERRO_VTK=OFF -DFERRO_HDF5=OFF -DFERRO_TESTS=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo > /tmp/ferro-fuzz-build.log 2>&1 || { tail -30 /tmp/ferro-fuzz-build.log; exit 1; }
cmake --build build-fuzz -j"$(nproc)" --target fuzz_case >> /tmp/ferro-fuzz-build.log 2>&1 ||
  { tail -30 /tmp/ferro-fuzz-build.log; exit 1; }
mkdir -p build-fuzz/corpus build-fuzz/seeds
cp cases/*.toml tests/bad_cases/*.toml build-fuzz/seeds/
cd build-fuzz
./tests/fuzz/fuzz_case -max_total_time="$secs" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 corpus seeds 2>&1 | tail -25
