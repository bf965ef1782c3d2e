#!/usr/bin/env bash
# The protocol dependence of one packing's jamming point (docs/jamming.md):
# for each seed, phi_c from the bisection (sweeps/geometry/jamming_point_base.json)
# against the first phi at which a compression of the same packing in steps
# of 1e-4 from phi = 0.8 exceeds the same threshold (1e-7 F0/<R>).
# Usage: plots/jamming_protocols.sh [N] [SEEDS]   (defaults 250, 8; ~30 s)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-250}; SEEDS=${2:-8}
FJ=./build/foamjam; B=sweeps/geometry/jamming_point_base.json
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
echo "seed,phi_c_bisect,phi_c_compress,difference"
for seed in $(seq "$SEEDS"); do
  b=$("$FJ" compress "$B" -o "$W/b.h5" --seed "$seed" --set geometry.N="$N" | sed -n 's/.*phi_c = \([0-9.]*\),.*/\1/p')
  c=$("$FJ" compress "$B" -o "$W/c.h5" --seed "$seed" --set geometry.N="$N" --protocol compress --phi-end 0.87 --points 700 \
      | awk '$6 + 0 > 1e-7 && !found { print $3; found = 1 }')
  rm -f "$W/b.h5" "$W/c.h5"
  awk -v s="$seed" -v b="$b" -v c="$c" 'BEGIN { printf "%d,%s,%s,%.5f\n", s, b, c, c - b }'
done
