#!/usr/bin/env bash
# Every figure of the paper, from foamjam sweeps.
#   bash plots/make_figures.sh quick   # reduced sweeps (sweeps/quick_figures/), a few minutes:
#                                      # out/quick_figures/*.h5 -> docs/figures/quick/
#   bash plots/make_figures.sh paper   # sweeps/paper/ at the paper's size (~30 min on 2 cores):
#                                      # out/paper/*.h5 -> docs/figures/paper/
# Sweeps already finished are kept (--resume); pass --rerun to start over.
# Builds foamjam first if needed (scripts/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
which=${1:-quick}
rerun=${2:-}
case "$which" in
  quick) sweeps=sweeps/quick_figures; runs=out/quick_figures; figs=docs/figures/quick ;;
  paper) sweeps=sweeps/paper; runs=out/paper; figs=docs/figures/paper ;;
  *) echo "make_figures.sh: got '$which'; expected quick or paper" >&2; exit 2 ;;
esac
[ -x build/foamjam ] || bash scripts/setup.sh
mkdir -p "$runs" "$figs"
for sw in flow flow_near energy energy_scaled unjam ramp ramp_fine ramp_long; do
  [ -e "$sweeps/$sw.json" ] || continue   # flow_near, energy_scaled, ramp_fine, ramp_long: paper only
  if [ "$rerun" = "--rerun" ] || [ ! -e "$runs/$sw.h5" ]; then mode=--force; else mode=--resume; fi
  echo "sweep $sweeps/$sw.json -> $runs/$sw.h5 ($mode)"
  build/foamjam sweep "$sweeps/$sw.json" -o "$runs/$sw.h5" $mode -q
done
/usr/bin/python3 plots/figures.py "$runs" "$figs"
