#!/usr/bin/env bash
# Every number and figure of REPRODUCTION.md's claims table, from its sweeps.
#
#   bash plots/reproduce.sh                 # the paper's size: every sweep of the table
#                                           # (sweeps/paper/), then the CSVs in docs/reproduction/,
#                                           # the figures in docs/figures/paper{,_body}/ and the
#                                           # table in REPRODUCTION.md
#   bash plots/reproduce.sh --without-size  # the same without unjam_size (N = 4000 and 16000,
#                                           # most of the time): its committed CSV is kept
#   bash plots/reproduce.sh --quick         # each sweep on a 200-bubble channel, 10 + 100 tau (~70 s):
#                                           # the whole pipeline in minutes; writes only under
#                                           # out/reproduce_quick/ (OUT=DIR to move it)
# Options: --rerun runs the sweeps again from the start (otherwise a finished sweep file is
# kept and an interrupted one resumed). FOAMJAM=path picks the binary (default build/foamjam,
# built by scripts/setup.sh if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
quick="" size=1 rerun=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --without-size) size="" ;;
    --rerun) rerun=1 ;;
    *) echo "reproduce.sh: got '$1'; expected --quick, --without-size or --rerun" >&2; exit 2 ;;
  esac
  shift
done
fj=${FOAMJAM:-build/foamjam}
[ -n "${FOAMJAM:-}" ] || [ -x build/foamjam ] || bash scripts/setup.sh
py=/usr/bin/python3
sweeps=$($py -c 'import sys; sys.path.insert(0, "plots"); import reproduction as r; print(" ".join(r.TABLE_SWEEPS))')
if [ -n "$quick" ]; then
  runs=${OUT:-out/reproduce_quick}
  src=$runs/sweeps csv=$runs/csv figs=$runs/figures
  mkdir -p "$runs"
  $py plots/reproduction.py quick-sweeps "$src"
else
  runs=${OUT:-out/reproduce}
  src=sweeps/paper csv=docs/reproduction figs=docs/figures
fi
mkdir -p "$runs"
start=$(date +%s)
for s in $sweeps; do
  if [ "$s" = unjam_size ] && [ -z "$size" ]; then
    echo "unjam_size: kept docs/reproduction/unjam_size.csv (--without-size)"
    cp docs/reproduction/unjam_size.csv "$runs/unjam_size.csv"
    continue
  fi
  if [ -n "$rerun" ] || [ ! -e "$runs/$s.h5" ]; then mode=--force; else mode=--resume; fi
  t0=$(date +%s)
  "$fj" sweep "$src/$s.json" -o "$runs/$s.h5" $mode -q
  echo "sweep $s: $(( $(date +%s) - t0 )) s"
done
echo "sweeps: $(( $(date +%s) - start )) s"
# One CSV per sweep (the summary joined with what the table reads from the jobs).
$py plots/reproduction.py extract "$runs" "$csv"
# The figures: the paper's inlet drive from the sweeps under their own names,
# the held drive from the body_* sweeps seen under the same names.
view=$runs/body_view
mkdir -p "$view"
for pair in flow:body_flow flow_near:body_flow_near energy:body_energy unjam:unjam_body ramp:body_ramp \
            ramp_long:body_ramp_long; do
  ln -sfn "../${pair#*:}.h5" "$view/${pair%%:*}.h5"
done
$py plots/figures.py "$runs" "$figs/paper"
$py plots/figures.py "$view" "$figs/paper_body"
$py plots/claims.py "$runs" "$figs/paper_body"
if [ -n "$quick" ]; then
  $py plots/reproduction.py table "$csv" "$runs/table.md" --quick
  $py plots/reproduction.py check "$csv" "$runs/table.md" --quick
  echo "quick: the table is $runs/table.md, its CSVs $csv/, its figures $figs/"
else
  $py plots/reproduction.py update "$csv" REPRODUCTION.md
  $py plots/reproduction.py check "$csv" REPRODUCTION.md
fi
echo "reproduce: $(( $(date +%s) - start )) s in all"
