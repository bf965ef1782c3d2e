#!/usr/bin/env bash
# Build with AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/
# and run the whole test suite there (both thread counts).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFOAMJAM_SANITIZE=address,undefined -DFOAMJAM_BENCH=OFF -DFOAMJAM_MPI=OFF >/dev/null
cmake --build build-asan -j"$(nproc)"
FOAMJAM_SCALE_JOBS=300 ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j1
