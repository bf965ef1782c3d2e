#!/usr/bin/env bash
# Fuzz the scene and sweep parsers with libFuzzer (Debian's clang) for a
# bounded time each, seeded from tests/corpus, the shipped scenes and
# sweeps. Any crash, sanitizer report (ASan + UBSan), uncaught exception
# other than InputError, hang (> 10 s on one input) or > 2 GiB is a failure;
# libFuzzer then writes the input as crash-* / timeout-* / oom-* into
# build-fuzz/ and this script exits non-zero.
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET]   (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-30}
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-dev >/dev/null
fi
bash scripts/setup.sh --deps-only >/dev/null
out=build-fuzz
mkdir -p "$out"
flags=(-std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -Iinclude -Isrc -DFOAMJAM_VERSION='"fuzz"')
clang++ "${flags[@]}" tests/fuzz/fuzz_scene.cpp src/scene/scene_json.cpp src/scene/scene.cpp -o "$out/fuzz_scene"
clang++ "${flags[@]}" tests/fuzz/fuzz_sweep.cpp src/scene/scene_json.cpp src/scene/scene.cpp src/scene/sweep_json.cpp -o "$out/fuzz_sweep"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/scene" "$work/sweep" "$work/scenes"
cp tests/corpus/scenes/*.json sweeps/scenes/*.json tests/scenes/*.json "$work/scene/"
cp tests/corpus/sweeps/*.json sweeps/quick.json sweeps/paper/*.json "$work/sweep/"
cp sweeps/scenes/*.json "$work/scenes/"  # bases the sweep seeds name by relative path
here=$(pwd)
for t in scene sweep; do
  echo "fuzzing the $t parser for $secs s ..."
  (cd "$work" && ASAN_OPTIONS=detect_leaks=1 "$here/$out/fuzz_$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
     -artifact_prefix="$here/$out/" -print_final_stats=1 "$work/$t" 2>"$work/$t.log") || {
    tail -40 "$work/$t.log"; echo "FAIL: the $t fuzzer found an input (see $out/)"; exit 1; }
  grep -E "stat::number_of_executed_units" "$work/$t.log" | sed "s/^/  $t: /"
done
echo "fuzzing: no crash, hang or leak"
