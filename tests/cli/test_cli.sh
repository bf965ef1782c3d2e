#!/usr/bin/env bash
# CLI checks: bad input exits 2 with one message naming the field and writes
# nothing; --steps 0 writes the prepared state; the same scene at 1 and 2
# threads gives identical result data (h5diff, run_info excluded).
set -u
FJ=$1; T=$2
. "$(dirname "$0")/lib.sh"

# expect_input_error NAME SCENE_TEXT PATTERN
expect_input_error() {
  printf '%s' "$2" > "$W/s.json"
  rm -f "$W/o.h5"
  out=$("$FJ" run "$W/s.json" -o "$W/o.h5" 2>&1); rc=$?
  if [ $rc -ne 2 ]; then bad "$1: exit $rc, expected 2 ($out)"; return; fi
  if [ -e "$W/o.h5" ]; then bad "$1: output written"; return; fi
  if ! grep -q -- "$3" <<<"$out"; then bad "$1: message '$out' lacks '$3'"; return; fi
  if [ "$(printf '%s\n' "$out" | wc -l)" -ne 1 ]; then bad "$1: more than one line: $out"; return; fi
  ok "$1"
}
expect_input_error unknown-key '{"forces": {"repulsion": {"F1": 1}}}' 'forces.repulsion.F1'
expect_input_error wrong-type '{"seed": "one"}' 'seed'
expect_input_error out-of-range '{"geometry": {"phi": 2}}' 'geometry.phi: got 2'
expect_input_error inconsistent '{"geometry": {"N": 5, "Lx": 10, "Ly": 5}}' 'geometry.N'
expect_input_error not-json '{"seed": ' 'not valid JSON'
expect_input_error unstable '{"geometry": {"N": 100, "aspect": 2}, "dynamics": {"mass": 0.005}}' 'raise dynamics.mass to at least'
expect_input_error drive-mode '{"forces": {"drive": {"mode": "pressure"}}}' 'forces.drive.mode: got "pressure"'
expect_input_error drive-nd-mode '{"forces": {"drive": {"mode": "plug", "N_d": "instantaneous"}}}' 'forces.drive.N_d'
expect_input_error drive-per-bubble '{"geometry": {"N": 100, "aspect": 2}, "forces": {"repulsion": {}, "viscous": {}, "drive": {"F_d": 0.8, "N_d": "instantaneous"}}}' 'forces.drive (F_d, mode)'

out=$("$FJ" run /nonexistent.json -o "$W/o.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q '/nonexistent.json' <<<"$out" && ok "unreadable scene" || bad "unreadable scene: $rc $out"
out=$("$FJ" run "$T/scenes/small.json" -o "$W/nodir/o.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'does not exist' <<<"$out" && ok "missing output dir" || bad "missing output dir: $rc $out"
out=$("$FJ" run "$T/scenes/small.json" -o "$W/o.h5" --threads 0 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- '--threads' <<<"$out" && ok "bad flag" || bad "bad flag: $rc $out"

# --from: a run continued from another run's frame (output.frames_exact)
# ends where the uninterrupted run ends, bit for bit; a missing source or
# frame is one line, exit 2, nothing written.
"$FJ" run "$T/scenes/small.json" -o "$W/fa.h5" -q --force --steps 600 --set output.frames_every=200 --set output.frames_exact=true \
  || bad "--from: source run"
"$FJ" run "$T/scenes/small.json" -o "$W/fb.h5" -q --force --steps 400 --set output.frames_every=200 --set output.frames_exact=true \
  --from "$W/fa.h5:1" || bad "--from: continued run"
/usr/bin/python3 - "$W/fa.h5" "$W/fb.h5" <<'PY' && ok "--from FILE:1: the continuation's last frame equals the uninterrupted run's" || bad "--from continuation differs"
import sys, h5py, numpy as np
a, b = (h5py.File(p, "r")["particles/bubbles"] for p in sys.argv[1:3])
for k in ("position", "velocity"):
    if not np.array_equal(a[k]["value"][-1], b[k]["value"][-1]):
        sys.exit(f"{k} differs")
PY
out=$("$FJ" run "$T/scenes/small.json" -o "$W/fc.h5" --from "$W/nothing.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- '^foamjam: error: --from: got ".*nothing.h5"; does not exist$' <<<"$out" && [ ! -e "$W/fc.h5" ] \
  && ok "--from a missing file: exit 2, one line, nothing written" || bad "--from missing: $rc $out"
out=$("$FJ" run "$T/scenes/small.json" -o "$W/fc.h5" --from "$W/fa.h5:7" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- 'the file has frames 0 .. 3' <<<"$out" && [ ! -e "$W/fc.h5" ] \
  && ok "--from a frame out of range: exit 2, the frames named" || bad "--from frame: $rc $out"

# unjam on a strong foam (alpha = 20) with the paper's inlet drive: the
# realised drive saturates going up, so the search stops there with a
# result (exit 0), not a runaway at F_d = 204.8.
cat > "$W/strong.json" <<'JSON'
{"seed": 1, "geometry": {"N": 300, "aspect": 3},
 "forces": {"repulsion": {}, "attraction": {"alpha": 20}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.1}},
 "run": {"transient": 20, "measure": 80}, "analysis": {"jam": {}}}
JSON
out=$("$FJ" unjam "$W/strong.json" -o "$W/strong.h5" 2>&1); rc=$?
sat=$(h5dump -a /analysis/unjamming/saturated "$W/strong.h5" 2>/dev/null | grep -c '(0): 1')
if [ $rc -eq 0 ] && grep -q 'not unjammed up to F_d = .*realised drive saturated' <<<"$out" && [ "$sat" -eq 1 ] \
   && grep -q 'jams   at t = ' <<<"$out"; then ok "unjam: a saturated drive ends the search with a result"
else bad "unjam saturated: rc $rc sat $sat: $out"; fi
out=$("$FJ" unjam "$W/strong.json" -o "$W/strong2.h5" --criterion sometimes 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- '--criterion' <<<"$out" && [ ! -e "$W/strong2.h5" ] && ok "unjam: bad --criterion refused" || bad "unjam --criterion: $rc $out"

# --set KEY=VALUE and --seed: one scene file serves a study; the resolved
# scene records the overrides; a bad one is one line, exit 2.
"$FJ" run "$T/scenes/small.json" -o "$W/set.h5" --steps 0 -q --set forces.drive.F_d=0.3 --set forces.drive.mode=body --seed 7 || bad "run --set"
sc=$(h5dump -d /parameters/scene "$W/set.h5" 2>/dev/null | tr -d '\\')
if grep -q '"F_d": 0.3' <<<"$sc" && grep -q '"mode": "body"' <<<"$sc" && grep -q '"seed": 7' <<<"$sc"; then ok "--set and --seed reach the resolved scene"
else bad "--set/--seed not in the resolved scene"; fi
out=$("$FJ" validate "$T/scenes/small.json" --set forces.drive.F_x=1 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'forces.drive.F_x' <<<"$out" && [ "$(wc -l <<<"$out")" -eq 1 ] && ok "--set of an unknown field: exit 2, one line" || bad "--set unknown: $rc $out"
out=$("$FJ" run "$T/scenes/small.json" -o "$W/set2.h5" --set nokey 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- '--set' <<<"$out" && [ ! -e "$W/set2.h5" ] && ok "--set without =: exit 2, nothing written" || bad "--set nokey: $rc $out"

# validate warns on attraction without repulsion or dissipation; a scene
# with nothing to minimise says so (it used to run 2e6 FIRE iterations).
printf '%s' '{"geometry": {"N": 100, "aspect": 2}, "forces": {"attraction": {"alpha": 0.5}}}' > "$W/attonly.json"
out=$("$FJ" validate "$W/attonly.json" 2>&1); rc=$?
[ $rc -eq 0 ] && grep -q 'warning: forces: attraction without repulsion' <<<"$out" && grep -q 'warning: forces: no viscous term' <<<"$out" \
  && ok "validate warns: attraction without repulsion or dissipation" || bad "validate warnings: $rc $out"
printf '%s' '{"geometry": {"N": 100, "aspect": 2}, "forces": {"viscous": {}, "drive": {}}}' > "$W/nomin.json"
out=$("$FJ" run "$W/nomin.json" -o "$W/nomin.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'nothing to minimise' <<<"$out" && [ ! -e "$W/nomin.h5" ] && ok "nothing to minimise: exit 2, one line" || bad "nothing to minimise: $rc $out"

# --steps 0: the prepared state with forces at step 0.
"$FJ" run "$T/scenes/small.json" -o "$W/zero.h5" --steps 0 -q || bad "steps 0 run"
steps=$(h5dump -d /particles/bubbles/position/step "$W/zero.h5" | grep -A1 DATA | tail -1 | tr -d ' ')
[ "$steps" = "(0):0" ] && ok "steps 0 frame" || bad "steps 0 frame: $steps"
status=$(h5dump -a /foamjam_status "$W/zero.h5" | grep '(0)')
grep -q complete <<<"$status" && ok "status complete" || bad "status: $status"

# Existing output without --force: refused, file untouched.
cp "$W/zero.h5" "$W/keep.h5"
out=$("$FJ" run "$T/scenes/small.json" -o "$W/zero.h5" --steps 5 2>&1); rc=$?
[ $rc -eq 2 ] && cmp -s "$W/zero.h5" "$W/keep.h5" && ok "no overwrite without --force" || bad "overwrite: $rc $out"

# Same scene at 1 and 2 threads: identical result data.
"$FJ" run "$T/scenes/small.json" -o "$W/t1.h5" --threads 1 -q || bad "run t1"
"$FJ" run "$T/scenes/small.json" -o "$W/t2.h5" --threads 2 -q || bad "run t2"
if h5diff --exclude-path /run_info "$W/t1.h5" "$W/t2.h5" >/dev/null; then ok "1 vs 2 threads identical"
else bad "1 vs 2 threads differ: $(h5diff --exclude-path /run_info "$W/t1.h5" "$W/t2.h5" | head -5)"; fi

# A run that fails midway (no dissipation: the drive accelerates the foam
# until the runaway check stops it) exits 3, names the step and bubble, and
# keeps what it wrote, marked failed.
cat > "$W/runaway.json" <<'JSON'
{"geometry": {"N": 100, "aspect": 2}, "forces": {"repulsion": {}, "drive": {"F_d": 1}},
 "stability": {"v_max": 5}, "run": {"transient": 0, "measure": 200}, "output": {"frames_every": 20}}
JSON
out=$("$FJ" run "$W/runaway.json" -o "$W/runaway.h5" 2>&1); rc=$?
if [ $rc -eq 3 ] && grep -q 'step [0-9]* .*bubble [0-9]* .*exceeds stability.v_max' <<<"$out"; then
  st=$(h5dump -a /foamjam_status "$W/runaway.h5" | grep '(0)')
  frames=$(h5dump -H -d /particles/bubbles/position/value "$W/runaway.h5" | grep -o 'DATASPACE  SIMPLE { ( [0-9]*' | grep -o '[0-9]*$')
  if grep -q failed <<<"$st" && [ "${frames:-0}" -ge 2 ]; then ok "runaway stops, keeps $frames frames, marked failed"
  else bad "runaway file: status '$st' frames '$frames'"; fi
else bad "runaway: exit $rc: $out"; fi

# Analyses end up in the file and in `foamjam analyze`; no analysis, no group.
cat > "$W/an.json" <<'JSON'
{"seed": 2, "geometry": {"N": 150, "aspect": 3},
 "forces": {"repulsion": {}, "attraction": {"alpha": 1}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.3}},
 "run": {"transient": 5, "measure": 15},
 "analysis": {"velocity_profile": {}, "centreline": {}, "flux": {}, "spectrum": {}, "contact_changes": {}, "jam": {},
              "autocorrelation": {"max_lag": 5}, "contact_network": {}, "neighbour_changes": {}}}
JSON
"$FJ" run "$W/an.json" -o "$W/an.h5" -q || bad "analysis run"
"$FJ" run "$W/an.json" -o "$W/an2.h5" -q --threads 2 || bad "analysis run, 2 threads"
"$FJ" run "$W/an.json" -o "$W/an1.h5" -q --threads 1 || bad "analysis run, 1 thread"
if h5diff --exclude-path /run_info "$W/an1.h5" "$W/an2.h5" >/dev/null; then ok "analyses identical at 1 and 2 threads"
else bad "analyses differ between 1 and 2 threads: $(h5diff --exclude-path /run_info "$W/an1.h5" "$W/an2.h5" | head -3)"; fi
out=$("$FJ" analyze "$W/an.h5" 2>&1); rc=$?
n=$(grep -c '^  analysis ' <<<"$out")
[ $rc -eq 0 ] && [ "$n" -eq 9 ] && grep -q 'complete' <<<"$out" && grep -q 'neighbour changes (power triangulation)' <<<"$out" && ok "analyze shows 9 analyses" || bad "analyze: $rc $n $out"
u=$(h5dump -a /analysis/centreline/mean/unit "$W/an.h5" 2>/dev/null | grep -c 'tau')
pm=$(h5dump -a /analysis/centreline/mean/parameters "$W/an.h5" 2>/dev/null | grep -c 'x_prime')
[ "$u" -ge 1 ] && [ "$pm" -ge 1 ] && ok "datasets carry a unit and parameters" || bad "units/parameters attributes missing ($u, $pm)"
h5ls "$W/zero.h5/analysis" >/dev/null 2>&1 && bad "a scene without analyses has /analysis" || ok "no analysis, no /analysis group"
echo "not hdf5" > "$W/junk.h5"
out=$("$FJ" analyze "$W/junk.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'not a readable HDF5 file' <<<"$out" && ok "analyze rejects a foreign file" || bad "analyze junk: $rc $out"
out=$("$FJ" analyze "$W/t1.h5" 2>&1) && ok "analyze a plain run" || bad "analyze plain: $out"

# unjam and ramp: bad flags are input errors; a ramp that never jams says so.
out=$("$FJ" unjam "$T/scenes/small.json" -o "$W/u.h5" --rel-tol 0 2>&1); rc=$?
[ $rc -eq 2 ] && [ ! -e "$W/u.h5" ] && ok "unjam bad --rel-tol" || bad "unjam bad flag: $rc $out"
out=$("$FJ" analyze "$W/an.h5" --spectrum no_such 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'stored: ' <<<"$out" && ok "analyze --spectrum of a missing observable" || bad "spectrum missing: $rc $out"
out=$("$FJ" analyze "$W/an.h5" --spectrum elastic_energy --csv 2>&1); rc=$?
[ $rc -eq 0 ] && [ "$(head -1 <<<"$out")" = "frequency,power" ] && ok "analyze --spectrum --csv" || bad "spectrum csv: $rc"

# validate prints what the scene is.
"$FJ" validate "$T/scenes/small.json" | grep -q '300 mobile' && ok "validate" || bad "validate"

# compress: bad protocols and scenes are one line, exit 2, nothing written;
# a bisection writes its jamming point, the same file at 1 and 2 threads,
# and analyze prints it.
cat > "$W/box.json" <<'JSON'
{"seed": 3, "domain": {"kind": "periodic_box"}, "geometry": {"N": 80, "phi": 0.8, "aspect": 1, "radii": "bidisperse"},
 "forces": {"repulsion": {}}, "prepare": {"tolerance": 1e-12}, "analysis": {"contact_number": {"min_overlap": 1e-11}}}
JSON
expect_compress_error() {  # NAME PATTERN ARGS...
  local name=$1 pat=$2; shift 2
  rm -f "$W/cp.h5"
  out=$("$FJ" compress "$@" -o "$W/cp.h5" 2>&1); rc=$?
  if [ $rc -eq 2 ] && [ ! -e "$W/cp.h5" ] && grep -q -- "$pat" <<<"$out" && [ "$(wc -l <<<"$out")" -eq 1 ]; then ok "compress: $name"
  else bad "compress $name: rc $rc: $out"; fi
}
expect_compress_error "a channel refused" 'domain.kind: got "channel"' "$T/scenes/small.json"
expect_compress_error "phi_end below the packing" 'compress.phi_end: got 0.7' "$W/box.json" --protocol compress --phi-end 0.7
expect_compress_error "unknown protocol" '--protocol' "$W/box.json" --protocol squeeze
expect_compress_error "points out of range" '--points' "$W/box.json" --protocol compress --points 0
"$FJ" compress "$W/box.json" -o "$W/cp1.h5" --above-points 4 --threads 1 -q || bad "compress t1"
"$FJ" compress "$W/box.json" -o "$W/cp2.h5" --above-points 4 --threads 2 -q || bad "compress t2"
if h5diff --exclude-path /run_info "$W/cp1.h5" "$W/cp2.h5" >/dev/null; then ok "compress: 1 vs 2 threads identical"
else bad "compress: 1 vs 2 threads differ"; fi
out=$("$FJ" analyze "$W/cp1.h5" 2>&1)
if grep -q 'phi_c = 0.8[0-9]* (bracket' <<<"$out" && grep -q '0 beyond isostatic' <<<"$out" \
   && h5dump -H -d /analysis/compression/packing_position "$W/cp1.h5" | grep -q '( 80, 2 )'; then ok "compress: analyze prints phi_c; the jammed packing is kept"
else bad "compress analyze: $out"; fi
"$FJ" sweep "$T/../sweeps/geometry/jamming_point_quick.json" -o "$W/jq.h5" -q || bad "compress sweep"
rows=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "phi_c") c = i } NR > 1 && $c > 0.8 && $c < 0.87 { n++ } END { print n + 0 }' "$W/jq.csv")
out=$("$FJ" analyze "$W/jq.h5" 2>&1)
# beta of harmonic discs is 1 (p ~ phi - phi_c; O'Hern et al. 2003): the
# four packings' mean within 0.1 of it.
beta=$(awk '/bidisperse 1.4, alpha 0, harmonic +100 / { print $16 }' <<<"$out")
[ "$rows" -eq 4 ] && grep -q 'across runs: jamming points' <<<"$out" && awk -v b="$beta" 'BEGIN { exit !(b > 0.9 && b < 1.1) }' \
  && ok "compress sweep: phi_c in the summary, beta = $beta in analyze" || bad "compress sweep: $rows rows, beta '$beta': $out"
printf '%s' '{"kind": "compress", "base": {"domain": {"kind": "periodic_box"}, "geometry": {"N": 80, "aspect": 1}, "forces": {"repulsion": {}}}, "compress": {"protocol": "compress", "points": 0}}' > "$W/cs.json"
out=$("$FJ" sweep "$W/cs.json" -o "$W/cs.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'sweep.compress.points: got 0' <<<"$out" && [ ! -e "$W/cs.h5" ] && ok "compress sweep: bad option refused" || bad "compress sweep option: $rc $out"
printf '%s' '{"kind": "compress", "base": {"geometry": {"N": 80}}}' > "$W/cs.json"
out=$("$FJ" sweep "$W/cs.json" -o "$W/cs.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'sweep job 0: domain.kind' <<<"$out" && [ ! -e "$W/cs.h5" ] && ok "compress sweep: a channel base refused" || bad "compress sweep channel: $rc $out"
exit $fail
