#!/usr/bin/env bash
# ThreadSanitizer on the parallel engine: builds tests/tsan/tsan_engine.cpp
# with the engine's sources (scene, list, forces, system, integrators) by
# Debian's clang with -fsanitize=thread and LLVM's libomp, runs it at 2
# threads with the Archer OMPT tool (so OpenMP's barriers and forks count as
# synchronisation), and fails on any report or on a 1-vs-2-thread difference.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --deps-only >/dev/null
archer=$(ls /usr/lib/llvm-*/lib/libarcher.so 2>/dev/null | head -1 || true)
if ! command -v clang++ >/dev/null || [ -z "$archer" ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libomp-dev >/dev/null
  archer=$(ls /usr/lib/llvm-*/lib/libarcher.so | head -1)
fi
mkdir -p build-tsan
# -Wno-pass-failed: the instrumented -O1 build cannot honour the engine's
# `omp simd` loops and clang says so for each; the release build's
# vectorisation is what counts (BENCHMARKS.md), not this one's.
# -Wno-unknown-attributes: the pair loop's GCC-only optimize attribute.
clang++ -std=c++20 -O1 -g -fopenmp -fsanitize=thread -Wno-pass-failed -Wno-unknown-attributes -Iinclude -Isrc -I/usr/include/eigen3 -DFOAMJAM_VERSION='"tsan"' \
  tests/tsan/tsan_engine.cpp src/scene/scene.cpp src/scene/scene_json.cpp src/geometry/domain.cpp src/geometry/neighbours.cpp \
  src/forces/force_field.cpp src/model/system.cpp src/model/prepare.cpp src/integrators/integrators.cpp src/core/interrupt.cpp \
  -o build-tsan/tsan_engine
# ignore_noninstrumented_modules: libomp itself is not instrumented (its
# allocator's memsets would be reported); Archer supplies its semantics.
OMP_NUM_THREADS=2 OMP_TOOL_LIBRARIES="$archer" TSAN_OPTIONS="halt_on_error=1 exitcode=66 ignore_noninstrumented_modules=1" \
  build-tsan/tsan_engine
echo "ThreadSanitizer: no race in the force loop, list builds or integrators"
