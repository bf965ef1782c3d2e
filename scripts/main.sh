#!/usr/bin/env bash
# Set up (packages, build) and run the main job: the quick sweep
# (sweeps/quick.json: 63 realisations over alpha, F_d and seed) into
# out/quick.h5 and out/quick.csv, printing its summary table, and its jam
# diagram (centreline velocity against the realised drive) to out/quick.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
./build/foamjam sweep sweeps/quick.json -o out/quick.h5 --force "$@"
echo "output: out/quick.h5 (every job under /jobs/job_NNNNN), summary out/quick.csv"
/usr/bin/python3 plots/quick_diagram.py out/quick.csv out/quick.png
