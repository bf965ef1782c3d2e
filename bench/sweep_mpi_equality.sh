#!/usr/bin/env bash
# MPI sweeps at scale: the same sweep of N tiny jobs (default 20000; 40
# bubbles, 5 steps each) run by one process on all cores and by
# `mpirun -np 3` (one dispatcher, two workers of one thread) must give the
# same job files and the same merged file, apart from /run_info (wall
# times, thread counts), and the same summary (the CSV, and the merged
# file's /sweep/summary_csv) apart from its runtime_s column.
# Compared with bench/h5_equal.py (every dataset and attribute). Prints the
# wall time of each sweep and of the comparison; writes
# bench/results/sweep_mpi_equality.json (or $OUT). Exit 1 when they differ.
# Usage: bench/sweep_mpi_equality.sh [N]   (FJ=path picks the binary)
set -euo pipefail
cd "$(dirname "$0")/.."
FJ=$(realpath "${FJ:-build/foamjam}")
OUT=${OUT:-bench/results/sweep_mpi_equality.json}
N=${1:-20000}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
W=$(mktemp -d -p "${TMPDIR:-/tmp}"); trap 'rm -rf "$W"' EXIT
cat > "$W/tiny.json" <<'JSON'
{"geometry": {"N": 40, "aspect": 1.5}, "forces": {"repulsion": {}, "viscous": {}, "drive": {"F_d": 0.1}},
 "run": {"transient": 0, "measure": 0.05}, "output": {"frames_every": 0}, "prepare": {"minimize": false}}
JSON
printf '{"base": "tiny.json", "axes": {"forces.drive.F_d": [0.1, 0.2]}, "seeds": %d}' $((N / 2)) > "$W/s.json"
now() { date +%s.%N; }
t0=$(now); "$FJ" sweep "$W/s.json" -o "$W/plain.h5" -q; t1=$(now)
mpirun -np 3 --oversubscribe "$FJ" sweep "$W/s.json" -o "$W/mpi.h5" -q --threads 1; t2=$(now)
same=1
/usr/bin/python3 bench/h5_equal.py "$W/plain.h5" "$W/mpi.h5" --exclude run_info summary_csv || same=0
/usr/bin/python3 bench/h5_equal.py "$W/plain.h5.jobs" "$W/mpi.h5.jobs" || same=0
# The summary, without its runtime_s column.
col=$(head -1 "$W/plain.csv" | tr , '\n' | grep -n '^runtime_s$' | cut -d: -f1)
cut -d, -f"$col" --complement "$W/plain.csv" > "$W/a.csv"; cut -d, -f"$col" --complement "$W/mpi.csv" > "$W/b.csv"
cmp -s "$W/a.csv" "$W/b.csv" || same=0
rows=$(($(wc -l < "$W/plain.csv") - 1))
t3=$(now)
json=$(awk -v n=$N -v r=$rows -v a=$t0 -v b=$t1 -v c=$t2 -v d=$t3 -v s=$same \
  'BEGIN { printf "{\"jobs\": %d, \"csv_rows\": %d, \"plain_s\": %.1f, \"mpi_np3_s\": %.1f, \"compare_s\": %.1f, \"equal\": %s}", n, r, b - a, c - b, d - c, s ? "true" : "false" }')
echo "$json" | tee "$OUT"
[ "$same" -eq 1 ]
