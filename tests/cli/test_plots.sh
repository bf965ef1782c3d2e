#!/usr/bin/env bash
# The figure scripts run on a tiny version of the figure sweeps and draw
# every figure; with a dataset removed they fail, naming it.
set -u
FJ=$(readlink -f "$1"); T=$(readlink -f "$2"); ROOT=$(readlink -f "$T/..")
. "$(dirname "$0")/lib.sh"
cd "$W"
mkdir -p sweeps/scenes runs figs
/usr/bin/python3 - "$ROOT/sweeps/quick_figures" <<'PY'
import json, sys, os
src = sys.argv[1]
for f in os.listdir(src + "/scenes"):
    s = json.load(open(f"{src}/scenes/{f}"))
    s["geometry"]["N"] = 120
    s["run"] = {"transient": 5, "measure": 25}
    if "contact_network" in s.get("analysis", {}):
        s["analysis"]["contact_network"] = {"times": [30]}
    json.dump(s, open(f"sweeps/scenes/{f}", "w"))
for sw in ["flow", "energy", "unjam", "ramp"]:
    s = json.load(open(f"{src}/{sw}.json"))
    if sw == "flow":
        s["axes"]["forces.drive.F_d"] = [0.2, 0.6]
        s["axes"]["forces.attraction.alpha"] = [0, 1.0]
    if sw == "unjam":
        s["axes"]["forces.attraction.alpha"] = [0, 1.0]; s["seeds"] = 2; s["unjam"] = {"rel_tol": 0.2}
    if sw == "ramp":
        s["axes"]["forces.attraction.alpha"] = [0, 1.0]; s["seeds"] = 1; s["ramp"] = {"step": 0.05, "duration": 10, "max_drive": 2}
    json.dump(s, open(f"sweeps/{sw}.json", "w"))
PY
for sw in flow energy unjam ramp; do
  "$FJ" sweep sweeps/$sw.json -o runs/$sw.h5 -q >/dev/null 2>&1 || bad "tiny sweep $sw"
done
out=$(/usr/bin/python3 "$ROOT/plots/figures.py" runs figs 2>&1); rc=$?
n=$(ls figs/fig_*.png 2>/dev/null | wc -l)
[ $rc -eq 0 ] && [ "$n" -eq 12 ] && [ -s figs/figures.json ] && ok "figures.py drew all $n figures from a tiny sweep" || bad "figures.py: exit $rc, $n figures: $out"
# The main job's jam diagram from a sweep CSV (the tiny flow sweep's).
out=$(/usr/bin/python3 "$ROOT/plots/quick_diagram.py" runs/flow.csv figs/quick.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/quick.png ] && ok "quick_diagram.py: $out" || bad "quick_diagram.py: exit $rc: $out"
# Remove one dataset: the script must fail and name it.
cp -r runs broken
/usr/bin/python3 -c "
import h5py
with h5py.File('broken/flow.h5', 'a') as f:
    del f['jobs/job_00000/analysis/velocity_profile/vx_scaled']
"
out=$(/usr/bin/python3 "$ROOT/plots/figures.py" broken figs2 2>&1); rc=$?
[ $rc -ne 0 ] && grep -q 'velocity_profile/vx_scaled is missing' <<<"$out" && ok "a missing dataset fails loudly: $out" || bad "missing dataset: exit $rc: $out"
rm runs/ramp.h5
out=$(/usr/bin/python3 "$ROOT/plots/figures.py" runs figs3 2>&1); rc=$?
[ $rc -ne 0 ] && grep -q 'ramp.h5 does not exist' <<<"$out" && ok "a missing sweep file fails loudly" || bad "missing file: exit $rc: $out"
# make_figures.sh quick writes where it is told and leaves the tracked tree
# as it was (it used to overwrite docs/figures/quick/).
before=$(git -C "$ROOT" status --porcelain 2>/dev/null)
out=$(FOAMJAM="$FJ" bash "$ROOT/plots/make_figures.sh" quick --figures "$W/qfigs" 2>&1); rc=$?
after=$(git -C "$ROOT" status --porcelain 2>/dev/null)
n=$(ls "$W"/qfigs/fig_*.png 2>/dev/null | wc -l)
if [ $rc -eq 0 ] && [ "$n" -ge 10 ] && [ "$before" = "$after" ]; then ok "make_figures.sh quick: $n figures in the named folder, git status unchanged"
else bad "make_figures.sh: rc $rc, $n figures, status changed: $(diff <(echo "$before") <(echo "$after"))"; fi
# The geometry figures: the obstacle's drag from a tiny obstacle sweep, and
# the velocity field from its run file; a run without frames fails naming
# the dataset.
/usr/bin/python3 - "$ROOT/sweeps/geometry/obstacle_quick.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["base"]["geometry"]["N"] = 200
s["base"]["run"] = {"transient": 2, "measure": 8}
s["base"]["output"]["frames_every"] = 100
s["axes"] = {"forces.attraction.alpha": [0, 1.0], "forces.drive.F_d": [0.1, 0.3]}
json.dump(s, open("obstacle.json", "w"))
PY
"$FJ" sweep obstacle.json -o runs/obstacle.h5 -q >/dev/null 2>&1 || bad "tiny obstacle sweep"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" drag runs/obstacle.csv figs/drag.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/drag.png ] && ok "geometry.py drag: $out" || bad "geometry.py drag: exit $rc: $out"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" field runs/obstacle.h5.jobs/job_00000.h5 figs/field.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/field.png ] && ok "geometry.py field: $out" || bad "geometry.py field: exit $rc: $out"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" field runs/nothing.h5 figs/none.png 2>&1); rc=$?
[ $rc -ne 0 ] && grep -q 'nothing.h5: no such file' <<<"$out" && ok "geometry.py: a missing run file fails loudly" || bad "geometry.py missing file: exit $rc: $out"
# The other domains' figures, from their quick sweeps made smaller: the
# jamming point from static packings in a periodic box, the Couette flow
# curve with its Herschel-Bulkley fits, the centreline speed in a
# constriction; each plot names its fit or writes its figure.
/usr/bin/python3 - "$ROOT/sweeps/geometry" <<'PY'
import json, sys
d = sys.argv[1]
for name, edit in [("jamming_quick", lambda s: s["axes"].update({"geometry.N": [200]})),
                   ("couette_quick", lambda s: s["axes"].update({"geometry.N": [200], "run.transient": [20], "run.measure": [60]})),
                   ("constriction_quick", lambda s: s["axes"].update({"geometry.N": [300], "run.transient": [20], "run.measure": [40]})),
                   ("bulk_shear_quick", lambda s: [j.update({"geometry.N": 200, "run.transient": 20, "run.measure": 60}) for j in s["jobs"]])]:
    s = json.load(open(f"{d}/{name}.json"))
    s["base"] = f"{d}/" + s["base"]
    edit(s)
    json.dump(s, open(f"{name}.json", "w"))
PY
for k in jamming couette constriction bulk_shear; do
  "$FJ" sweep ${k}_quick.json -o runs/$k.h5 -q >/dev/null 2>&1 || bad "tiny $k sweep"
done
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" jamming runs/jamming.csv figs/jamming.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/jamming.png ] && grep -q 'phi_c = 0\.[78]' <<<"$out" && ok "geometry.py jamming: $(head -1 <<<"$out")" || bad "geometry.py jamming: exit $rc: $out"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" flow runs/couette.csv figs/flow.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/flow.png ] && grep -q 'sigma_y = ' <<<"$out" && ok "geometry.py flow: $(head -1 <<<"$out")" || bad "geometry.py flow: exit $rc: $out"
# analyze of both sweeps: each flow curve's fit with its bootstrap errors,
# then the two side by side.
out=$("$FJ" analyze runs/couette.h5 runs/bulk_shear.h5 2>&1)
grep -q 'flow curve without walls, Lees-Edwards' <<<"$out" && grep -q 'sigma_y = .* +- .*bootstrap' <<<"$out" \
  && grep -A3 'with and without walls' <<<"$out" | grep -q '^  *0 ' && ok "analyze: both flow curves and their fits side by side" \
  || bad "analyze flow curves: $out"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" flow runs/couette.csv runs/bulk_shear.csv figs/flows.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/flows.png ] && grep -q '^walls alpha' <<<"$out" && grep -q '^Lees-Edwards alpha' <<<"$out" \
  && ok "geometry.py flow, walls and Lees-Edwards overlaid" || bad "geometry.py flow (two sweeps): exit $rc: $out"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" centre runs/constriction.csv figs/centre.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/centre.png ] && ok "geometry.py centre: $out" || bad "geometry.py centre: exit $rc: $out"
# The hopper clogging study in small: analyze's table and the figure's
# own computation from the jobs' records give the same clog probabilities.
"$FJ" sweep "$ROOT/sweeps/geometry/hopper_clog_quick.json" -o runs/hopper.h5 -q >/dev/null 2>&1 || bad "hopper clogging quick sweep"
an=$("$FJ" analyze runs/hopper.h5 2>&1 | sed -n '/hopper clogging per/,$p')
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" hopper runs/hopper.h5 figs/hopper.png 2>&1); rc=$?
pa=$(awk '$1 ~ /^[0-9.]+$/ && NF > 8 {print $3, $5}' <<<"$an")
pp=$(awk '$1 ~ /^[0-9.]+$/ {printf "%g %g\n", $3, $5}' <<<"$out")
[ $rc -eq 0 ] && [ -s figs/hopper.png ] && [ -n "$pa" ] && [ "$pa" = "$pp" ] && ok "analyze and geometry.py hopper: the same clog probabilities ($(tr '\n' ';' <<<"$pa"))" \
  || bad "hopper study: exit $rc: analyze [$pa] plot [$pp]: $an $out"
# Layering at sheared walls, from a short Couette run's frames.
"$FJ" run "$ROOT/sweeps/geometry/couette_base.json" -o runs/layers.h5 -q --set geometry.N=200 --set run.transient=5 \
  --set run.measure=20 --set output.frames_every=100 >/dev/null 2>&1 || bad "Couette run with frames"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" layers runs/layers.h5 figs/layers.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/layers.png ] && grep -q ' 0- 2 <R> from the wall: max ' <<<"$out" && ok "geometry.py layers: $(sed -n 2p <<<"$out")" || bad "geometry.py layers: exit $rc: $out"
# The shear modulus against phi - phi_c from a tiny compress sweep with
# simple shear (Lees-Edwards images at rest).
printf '%s' "{\"kind\": \"compress\", \"base\": \"$ROOT/sweeps/geometry/jamming_point_base.json\", \"compress\": {\"protocol\": \"bisect\", \"above_points\": 4, \"above_min\": 1e-4, \"above_max\": 0.1, \"shear_strain\": 1e-6, \"shear\": \"simple\"}, \"axes\": {\"geometry.N\": [64]}, \"seeds\": 2}" > gs.json
"$FJ" sweep gs.json -o runs/gs.h5 -q >/dev/null 2>&1 || bad "tiny compress sweep with simple shear"
out=$(/usr/bin/python3 "$ROOT/plots/jamming.py" --modulus runs/gs.h5 figs/G.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/G.png ] && grep -q 'simple shear: G at phi - phi_c' <<<"$out" && ok "jamming.py --modulus: $(head -1 <<<"$out")" || bad "jamming.py --modulus: exit $rc: $out"
"$FJ" run "$ROOT/sweeps/geometry/constriction_base.json" -o runs/map.h5 -q --set geometry.N=300 --set run.transient=5 \
  --set run.measure=10 --set 'analysis.field={"nx": 20, "sections": [0.5, 0, 0.5, 1]}' >/dev/null 2>&1 || bad "constriction run with a field"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" map runs/map.h5 figs/map.png 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s figs/map.png ] && ok "geometry.py map: $out" || bad "geometry.py map: exit $rc: $out"
out=$(/usr/bin/python3 "$ROOT/plots/geometry.py" map runs/jamming.h5.jobs/job_00000.h5 figs/none.png 2>&1); rc=$?
[ $rc -ne 0 ] && grep -q 'analysis/field/vx is missing' <<<"$out" && ok "geometry.py map: a run without a field fails naming it" || bad "geometry.py map without field: exit $rc: $out"
out=$("$FJ" analyze runs/couette.h5 2>&1); rc=$?
[ $rc -eq 0 ] && grep -q 'Herschel-Bulkley sigma = sigma_y' <<<"$out" && ok "analyze of a Couette sweep: the flow curve and its fit" || bad "analyze couette: exit $rc: $out"
# The re-judged claims' figures (plots/claims.py) from tiny versions of
# their sweeps; a missing sweep fails naming its file.
mkdir -p claims/scenes claims/paper
/usr/bin/python3 - "$ROOT/sweeps" <<'PY'
import json, sys, os
src = sys.argv[1]
for f in ["paper_flow.json", "paper_energy.json", "paper_unjam.json"]:
    s = json.load(open(f"{src}/scenes/{f}"))
    s["geometry"]["N"] = 120
    s["run"] = {"transient": 5, "measure": 30}
    s["output"]["frames_every"] = 1000
    if "contact_network" in s.get("analysis", {}):
        del s["analysis"]["contact_network"]
    if "autocorrelation" in s.get("analysis", {}):
        s["analysis"]["autocorrelation"]["max_lag"] = 5
    json.dump(s, open(f"claims/scenes/{f}", "w"))
for sw in ["body_flow_near", "body_spectrum_welch", "body_autocorrelation", "body_contacts", "body_t1", "unjam_body_softwalls", "unjam_size"]:
    s = json.load(open(f"{src}/paper/{sw}.json"))
    ax = s["axes"]
    if s["kind"] == "unjam": s["seeds"] = 2; s["unjam"]["rel_tol"] = 0.2
    if "geometry.N" in ax: ax["geometry.N"] = [240]
    if "forces.drive.F_d" in ax: ax["forces.drive.F_d"] = [0.3, 0.6]
    if "forces.attraction.alpha" in ax: ax["forces.attraction.alpha"] = [0, 1.0]
    if "analysis.spectrum.segment" in ax: ax["analysis.spectrum.segment"] = [5]
    json.dump(s, open(f"claims/paper/{sw}.json", "w"))
PY
for sw in body_flow_near body_spectrum_welch body_autocorrelation body_contacts body_t1 unjam_body_softwalls unjam_size; do
  "$FJ" sweep claims/paper/$sw.json -o runs/$sw.h5 -q >/dev/null 2>&1 || bad "tiny sweep $sw"
done
out=$(/usr/bin/python3 "$ROOT/plots/claims.py" runs figs 2>&1); rc=$?
n=$(ls figs/fig_claim*.png 2>/dev/null | wc -l)
[ $rc -eq 0 ] && [ "$n" -eq 5 ] && ok "claims.py drew the 5 claims' figures" || bad "claims.py: exit $rc, $n figures: $out"
rm runs/body_t1.csv
out=$(/usr/bin/python3 "$ROOT/plots/claims.py" runs figs claim6 2>&1); rc=$?
[ $rc -ne 0 ] && grep -q 'body_t1.csv does not exist' <<<"$out" && ok "claims.py: a missing sweep fails naming it" || bad "claims.py missing file: exit $rc: $out"
exit $fail
