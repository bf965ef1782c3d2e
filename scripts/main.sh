#!/usr/bin/env bash
# Set up (packages, build) and run the main job: the paper's scene into
# out/paper.h5, then print where the output is.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
./build/foamjam run sweeps/scenes/paper.json -o out/paper.h5 --force "$@"
echo "output: out/paper.h5 (H5MD; list it with: h5ls -r out/paper.h5)"
