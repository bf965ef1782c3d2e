#!/usr/bin/env bash
# Every figure of the paper, from foamjam sweeps.
#   bash plots/make_figures.sh quick   # reduced sweeps (sweeps/quick_figures/), a few minutes:
#                                      # out/quick_figures/*.h5 -> out/figures/quick/
#   bash plots/make_figures.sh paper   # sweeps/paper/ at the paper's size (~30 min on 2 cores):
#                                      # out/paper/*.h5 -> out/figures/paper/
# Options (after quick|paper):
#   --figures DIR    write the figures to DIR (default out/figures/<quick|paper>)
#   --update-docs    write them to docs/figures/<quick|paper>/, the tracked copies
#   --rerun          run the sweeps again from the start
# Sweeps already finished are kept (--resume) unless --rerun.
# Builds foamjam first if needed (scripts/setup.sh); FOAMJAM=path picks a binary.
set -euo pipefail
cd "$(dirname "$0")/.."
which=${1:-quick}
[ $# -gt 0 ] && shift
case "$which" in
  quick) sweeps=sweeps/quick_figures; runs=out/quick_figures ;;
  paper) sweeps=sweeps/paper; runs=out/paper ;;
  *) echo "make_figures.sh: got '$which'; expected quick or paper" >&2; exit 2 ;;
esac
figs=out/figures/$which
rerun=""
while [ $# -gt 0 ]; do
  case "$1" in
    --figures) [ $# -ge 2 ] || { echo "make_figures.sh: --figures needs a directory" >&2; exit 2; }; figs=$2; shift 2 ;;
    --update-docs) figs=docs/figures/$which; shift ;;
    --rerun) rerun=--rerun; shift ;;
    *) echo "make_figures.sh: got '$1'; expected --figures DIR, --update-docs or --rerun" >&2; exit 2 ;;
  esac
done
# FOAMJAM: the foamjam binary to use (default build/foamjam, built if missing).
fj=${FOAMJAM:-build/foamjam}
[ -n "${FOAMJAM:-}" ] || [ -x build/foamjam ] || bash scripts/setup.sh
mkdir -p "$runs" "$figs"
for sw in flow flow_near energy energy_scaled unjam ramp ramp_fine ramp_long; do
  [ -e "$sweeps/$sw.json" ] || continue   # flow_near, energy_scaled, ramp_fine, ramp_long: paper only
  if [ -n "$rerun" ] || [ ! -e "$runs/$sw.h5" ]; then mode=--force; else mode=--resume; fi
  echo "sweep $sweeps/$sw.json -> $runs/$sw.h5 ($mode)"
  "$fj" sweep "$sweeps/$sw.json" -o "$runs/$sw.h5" $mode -q
done
/usr/bin/python3 plots/figures.py "$runs" "$figs"
echo "figures: $figs/"
