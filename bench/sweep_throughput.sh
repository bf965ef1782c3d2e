#!/usr/bin/env bash
# Sweep throughput for the paper's scene: 4 realisations (seeds 1-4, 500 tau
# each, alpha = 1, F_d = 0.5), run (a) with one thread, (b) two jobs at a
# time on two threads, (c) one job at a time with two threads inside it.
# Prints wall seconds and realisations per hour; one run, so compare the
# ratios. Usage: bench/sweep_throughput.sh [build/foamjam]
set -euo pipefail
FJ=${1:-build/foamjam}
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
root=$(cd "$(dirname "$0")/.." && pwd)
cat > "$W/s.json" <<JSON
{"kind": "run", "base": "$root/sweeps/scenes/paper.json", "seeds": 4}
JSON
run() {  # LABEL ARGS...
  local label=$1; shift
  local t0=$(date +%s.%N)
  "$FJ" sweep "$W/s.json" -o "$W/o.h5" --force -q "$@"
  local t1=$(date +%s.%N)
  awk -v l="$label" -v a="$t0" -v b="$t1" 'BEGIN { s = b - a; printf "%-40s %8.2f s  %8.0f realisations/hour\n", l, s, 4 * 3600 / s }'
}
run "1 thread (jobs one after another)" --threads 1
run "2 threads, 2 jobs at a time" --threads 2 --threads-per-job 1
run "2 threads, 1 job at a time (2 inside)" --threads 2 --threads-per-job 2
