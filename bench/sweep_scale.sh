#!/usr/bin/env bash
# Sweeps at scale: N tiny jobs (40 bubbles, 5 steps, no minimisation) on
# all cores, for each N given (default 1000 10000). Per N: the sweep's wall
# time and jobs/s, the merge alone (a --resume of the finished sweep:
# status checks and the merge), the peak resident memory of each, the
# merged file's size and the job files' total; and the --dry-run time and
# memory. Writes bench/results/sweep_scale.csv (or $OUT). One run: compare
# the ratios between N.
# Usage: bench/sweep_scale.sh [N ...]   (FJ=path picks the binary)
set -euo pipefail
cd "$(dirname "$0")/.."
FJ=${FJ:-build/foamjam}
OUT=${OUT:-bench/results/sweep_scale.csv}
W=$(mktemp -d -p "${TMPDIR:-/tmp}"); trap 'rm -rf "$W"' EXIT
cat > "$W/tiny.json" <<'JSON'
{"geometry": {"N": 40, "aspect": 1.5}, "forces": {"repulsion": {}, "viscous": {}, "drive": {"F_d": 0.1}},
 "run": {"transient": 0, "measure": 0.05}, "output": {"frames_every": 0}, "prepare": {"minimize": false}}
JSON
timed() {  # FILE CMD...: wall seconds and peak RSS (KiB) of CMD into FILE
  local f=$1; shift
  /usr/bin/time -f "%e %M" -o "$f" "$@" >/dev/null 2>&1 || true
}
echo "jobs,sweep_s,jobs_per_s,sweep_rss_mb,merge_s,merge_rss_mb,dry_run_s,dry_run_rss_mb,merged_mb,job_files_mb" > "$OUT"
for n in "${@:-1000 10000}"; do
  for N in $n; do
    printf '{"base": "tiny.json", "axes": {"forces.drive.F_d": [0.1, 0.2]}, "seeds": %d}' $((N / 2)) > "$W/s.json"
    rm -rf "$W/o.h5" "$W/o.h5.jobs" "$W/o.csv"
    timed "$W/d" "$FJ" sweep "$W/s.json" --dry-run
    timed "$W/t" "$FJ" sweep "$W/s.json" -o "$W/o.h5" -q
    timed "$W/m" "$FJ" sweep "$W/s.json" -o "$W/o.h5" -q --resume
    read -r ds dm < "$W/d"; read -r ts tm < "$W/t"; read -r ms mm < "$W/m"
    merged=$(du -sm "$W/o.h5" | cut -f1); jobs=$(du -sm "$W/o.h5.jobs" | cut -f1)
    rows=$(($(wc -l < "$W/o.csv") - 1))
    [ "$rows" -eq "$N" ] || { echo "sweep_scale: $N jobs gave $rows CSV rows" >&2; exit 1; }
    line=$(awk -v N=$N -v ts=$ts -v tm=$tm -v ms=$ms -v mm=$mm -v ds=$ds -v dm=$dm -v mg=$merged -v jb=$jobs \
      'BEGIN { printf "%d,%.2f,%.1f,%.0f,%.2f,%.0f,%.2f,%.0f,%d,%d", N, ts, N / ts, tm / 1024, ms, mm / 1024, ds, dm / 1024, mg, jb }')
    echo "$line" | tee -a "$OUT"
  done
done
