#!/usr/bin/env bash
# What foamjam prints and writes is right, labelled and complete: the
# summary table's cells against the CSV, the box each domain writes (H5MD
# boundary and walls, extended XYZ pbc), units on every dataset, the
# obstacle's force in one normalisation.
set -u
FJ=$1; T=$2
. "$(dirname "$0")/lib.sh"
CHK="/usr/bin/python3 $(dirname "$0")/check_outputs.py"
write_base "$W/base.json"

# A sweep's table: printed by `sweep` and by `analyze`, against the CSV.
cat > "$W/s.json" <<'JSON'
{"kind": "run", "base": "base.json", "axes": {"forces.attraction.alpha": [0, 1], "forces.drive.F_d": [0.02, 0.3]},
 "seeds": 1}
JSON
"$FJ" sweep "$W/s.json" -o "$W/s.h5" --threads 2 > "$W/sweep.txt" 2>/dev/null || bad "sweep ran"
$CHK table "$W/sweep.txt" "$W/s.csv" && ok "sweep's table = CSV" || bad "sweep's table: $(cat "$W/sweep.txt")"
"$FJ" analyze "$W/s.h5" > "$W/analyze.txt" 2>&1 || bad "analyze ran"
$CHK table "$W/analyze.txt" "$W/s.csv" && ok "analyze's table = CSV" || bad "analyze's table"
# Columns for terms the sweep's scenes lack (obstacle, shear) are left out.
grep -q "obstacle_drag\|shear_stress" "$W/sweep.txt" && bad "table prints columns no job has" || ok "no empty columns"

# Each domain labels its box from the domain itself.
run_domain() {  # NAME SCENE_JSON
  printf '%s' "$2" > "$W/$1.json"
  "$FJ" run "$W/$1.json" -o "$W/$1.h5" -q --force > "$W/$1.log" 2>&1 || { bad "$1 ran: $(cat "$W/$1.log")"; return 1; }
  "$FJ" export "$W/$1.h5" -o "$W/$1.xyz" --force > /dev/null 2>&1 || { bad "$1 export"; return 1; }
}
TERMS='"forces": {"repulsion": {}, "viscous": {}'
RUN='"run": {"transient": 1, "measure": 2}, "output": {"frames_every": 100, "observables_every": 10}'
run_domain channel "{\"geometry\": {\"N\": 150, \"aspect\": 3}, $TERMS, \"drive\": {\"F_d\": 0.1}}, $RUN}" &&
  { $CHK box "$W/channel.h5" none "lined with rows of fixed bubbles" && $CHK pbc "$W/channel.xyz" F && $CHK units "$W/channel.h5" &&
    ok "channel: [periodic, none], pbc T F F, units" || bad "channel labels"; }
run_domain box "{\"domain\": {\"kind\": \"periodic_box\"}, \"geometry\": {\"N\": 200, \"phi\": 0.9, \"aspect\": 1}, $TERMS}, $RUN}" &&
  { $CHK box "$W/box.h5" periodic "none: periodic in x and y" && $CHK pbc "$W/box.xyz" T && $CHK units "$W/box.h5" &&
    ok "periodic box: [periodic, periodic], pbc T T F, units" || bad "periodic box labels"; }
run_domain couette "{\"geometry\": {\"N\": 150, \"aspect\": 2}, \"domain\": {\"kind\": \"couette\", \"speed\": 0.1}, $TERMS}, $RUN}" &&
  { $CHK box "$W/couette.h5" none "moving along x: the bottom row at -0.05 and the top row at 0.05" 0.1 && $CHK pbc "$W/couette.xyz" F &&
    ok "plane Couette: walls move at -+U/2, stated" || bad "Couette labels"; }
run_domain lees_edwards "{\"domain\": {\"kind\": \"lees_edwards\", \"shear_rate\": 0.01}, \"geometry\": {\"N\": 200, \"phi\": 0.9, \"aspect\": 1}, $TERMS}, $RUN}" &&
  { $CHK box "$W/lees_edwards.h5" periodic "with Lees-Edwards boundaries across y (simple shear at rate 0.01" && $CHK pbc "$W/lees_edwards.xyz" T &&
    h5dump -a /particles/bubbles/box/lees_edwards_shear_rate "$W/lees_edwards.h5" 2>/dev/null | grep -q "0.01" &&
    ok "Lees-Edwards box: [periodic, periodic], the shear stated" || bad "Lees-Edwards labels"; }
run_domain obstacle "{\"geometry\": {\"N\": 300, \"aspect\": 3}, \"domain\": {\"kind\": \"obstacle\", \"x\": 0.5, \"y\": 0.5, \"radius\": 3}, $TERMS, \"drive\": {\"F_d\": 0.1, \"mode\": \"body\"}}, $RUN}" &&
  { $CHK box "$W/obstacle.h5" none "an obstacle: a ring of fixed bubbles" && $CHK obstacle "$W/obstacle.h5" && $CHK units "$W/obstacle.h5" &&
    ok "obstacle: labelled, its force in F0 everywhere" || bad "obstacle"; }
run_domain constriction "{\"geometry\": {\"N\": 300, \"aspect\": 3}, \"domain\": {\"kind\": \"constriction\", \"x\": 0.5, \"width_ratio\": 0.5, \"length\": 0.3, \"taper\": 0.1}, $TERMS, \"drive\": {\"F_d\": 0.1, \"mode\": \"body\"}}, $RUN}" &&
  { $CHK box "$W/constriction.h5" none "both walls step in" && $CHK pbc "$W/constriction.xyz" F && ok "constriction: labelled" || bad "constriction labels"; }
# The obstacle's drag is printed in F0 beside its lift, and in the CSV.
"$FJ" analyze "$W/obstacle.h5" | grep -q "obstacle: drag .*, lift .* F0 (time means)" && ok "analyze prints the drag in F0" || bad "analyze obstacle line"
# The force on the fixed bubbles is named for what they are: the walls in a
# channel, the obstacle's ring in a periodic array (which has no walls).
"$FJ" analyze "$W/channel.h5" | grep -q "^  drive: .*, walls take " && ok "analyze: the channel's walls take the drive" || bad "analyze channel drive line"
printf '%s' "{\"domain\": {\"kind\": \"obstacle_array\", \"x\": 0.5, \"y\": 0.5, \"radius\": 2}, \"geometry\": {\"N\": 200, \"aspect\": 1}, $TERMS, \"drive\": {\"F_d\": 0.05, \"mode\": \"body\"}}, $RUN}" > "$W/array.json"
out=$("$FJ" run "$W/array.json" -o "$W/array.h5" --force 2>&1; "$FJ" analyze "$W/array.h5" 2>&1)
[ "$(grep -c "obstacle's bubbles take" <<<"$out")" -eq 2 ] && ! grep -q "walls" <<<"$out" &&
  ok "obstacle array: run and analyze name the obstacle, never walls" || bad "obstacle array wording: $out"

# Messages a new user meets.
out=$("$FJ" run "$W/s.json" -o "$W/x.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "this is a sweep file.*foamjam sweep" <<<"$out" && [ ! -e "$W/x.h5" ] \
  && ok "run of a sweep file: says it is one" || bad "run of a sweep file: $rc $out"
printf '%s' "{\"geometry\": {\"N\": 150, \"aspect\": 3}, $TERMS}, $RUN}" > "$W/nodrive.json"
out=$("$FJ" run "$W/nodrive.json" -o "$W/nd.h5" --steps 1 -q --set forces.drive.F_d=0.3 2>&1); rc=$?
[ $rc -eq 0 ] && grep -q "warning: --set switched on forces.drive" <<<"$out" && ok "--set adding a term warns" || bad "--set warning: $rc $out"
out=$("$FJ" run "$W/nodrive.json" -o "$W/nd.h5" --steps 1 -q --force --set forces.viscous.b=2 2>&1)
grep -q "warning" <<<"$out" && bad "--set of a present term warned: $out" || ok "--set of a present term: no warning"
# One sample in the measured window: its std is "-", with n = 1.
printf '%s' "{\"geometry\": {\"N\": 150, \"aspect\": 3}, $TERMS}, \"run\": {\"transient\": 0, \"measure\": 0.01}, \"output\": {\"observables_every\": 1}}" > "$W/one.json"
"$FJ" run "$W/one.json" -o "$W/one.h5" -q 2>/dev/null
out=$("$FJ" analyze "$W/one.h5" 2>&1)
grep -q "kinetic_energy .*(-)  n = 1" <<<"$out" && ! grep -q nan <<<"$out" && ok "analyze of one sample: std -, n = 1" || bad "analyze one sample: $out"

exit $fail
