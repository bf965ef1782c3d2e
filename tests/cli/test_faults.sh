#!/usr/bin/env bash
# Faults and bad input (issue 6):
#  - every file of tests/corpus/scenes and tests/corpus/sweeps: exit 2, one
#    line naming what is wrong, nothing written;
#  - broken and foreign HDF5 files given to analyze and to sweep --resume;
#  - output problems: an unwritable place, a file-size limit (disk full),
#    an output open in another run;
#  - checkpoints: a run killed (SIGKILL) before its first checkpoint, after
#    one, and stopped by SIGTERM, then --resume, gives a file identical to
#    an uninterrupted run (h5diff, run_info excluded), also with sheared
#    walls; a file under the output's name is always a closed one.
set -u
FJ=$(readlink -f "$1"); T=$(readlink -f "$2"); ROOT=$(readlink -f "$T/..")
. "$(dirname "$0")/lib.sh"
cd "$W"
# wait_for FILE: until FILE exists (at most ~10 s).
wait_for() { for _ in $(seq 2000); do [ -e "$1" ] && return 0; sleep 0.005; done; return 1; }

# --- the corpus ---
n_scenes=$(ls "$T"/corpus/scenes/*.json 2>/dev/null | wc -l); n_sweeps=$(ls "$T"/corpus/sweeps/*.json 2>/dev/null | wc -l)
[ "$n_scenes" -ge 30 ] && [ "$n_sweeps" -ge 10 ] || bad "corpus: only $n_scenes scenes and $n_sweeps sweeps found in $T/corpus"
for f in "$T"/corpus/scenes/*.json; do
  n=$(basename "$f")
  for cmd in validate run; do
    rm -f o.h5 o.h5.part
    if [ $cmd = run ]; then out=$("$FJ" run "$f" -o o.h5 2>&1); else out=$("$FJ" validate "$f" 2>&1); fi
    rc=$?
    lines=$(printf '%s\n' "$out" | wc -l)
    if [ $rc -ne 2 ] || [ "$lines" -ne 1 ] || [ -e o.h5 ] || [ -e o.h5.part ] || ! grep -q '^foamjam: error: ' <<<"$out"; then
      bad "corpus scene $n ($cmd): exit $rc, $lines lines: $out"
    fi
  done
done
ok "corpus: every broken scene gives exit 2, one message, no output ($(ls "$T"/corpus/scenes/*.json | wc -l) files)"
for f in "$T"/corpus/sweeps/*.json; do
  n=$(basename "$f")
  rm -rf sw.h5 sw.h5.jobs sw.csv
  out=$("$FJ" sweep "$f" -o sw.h5 2>&1); rc=$?
  lines=$(printf '%s\n' "$out" | wc -l)
  if [ $rc -ne 2 ] || [ "$lines" -ne 1 ] || [ -e sw.h5 ] || [ -e sw.h5.jobs ] || [ -e sw.csv ]; then
    bad "corpus sweep $n: exit $rc, $lines lines: $out"
  fi
done
ok "corpus: every broken sweep gives exit 2, one message, nothing written ($(ls "$T"/corpus/sweeps/*.json | wc -l) files)"

# --- broken and foreign HDF5 ---
"$FJ" run "$T/scenes/small.json" -o good.h5 -q --steps 200 || bad "small run"
head -c 3000 good.h5 > truncated.h5
printf 'not hdf5 at all' > text.h5
h5mkgrp -p foreign.h5 /some/group
for f in truncated.h5 text.h5 foreign.h5; do
  out=$("$FJ" analyze "$f" 2>&1); rc=$?
  [ $rc -eq 2 ] && grep -q "$f" <<<"$out" && ok "analyze $f: exit 2 ($out)" || bad "analyze $f: exit $rc: $out"
done
write_base base.json
cat > sw.json <<'JSON'
{"kind": "run", "base": "base.json", "axes": {"forces.drive.F_d": [0.05, 0.2]}}
JSON
"$FJ" sweep sw.json -o sw.h5 -q >/dev/null 2>&1
job=$(ls sw.h5.jobs/*.h5 | head -1)
cp truncated.h5 "$job"
out=$("$FJ" sweep sw.json -o sw.h5 --resume -q 2>&1); rc=$?
# A broken job file is not a finished job: resume runs it again.
if [ $rc -eq 0 ] && [ "$(h5dump -a /foamjam_status "$job" 2>/dev/null | grep -c complete)" -ge 1 ]; then
  ok "sweep --resume re-runs a broken job file"
else bad "sweep --resume with a broken job file: exit $rc: $out"; fi
printf 'junk' > sw2.h5
out=$("$FJ" sweep sw.json -o sw2.h5 --resume -q 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'sw2.h5' <<<"$out" && ok "sweep --resume onto a foreign output: exit 2 ($out)" || bad "sweep --resume foreign output: exit $rc: $out"

# --- output problems ---
out=$("$FJ" run "$T/scenes/small.json" -o /proc/foamjam_cannot_write.h5 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'not writable\|cannot be created' <<<"$out" && ok "unwritable place: exit 2" || bad "unwritable: exit $rc: $out"
# Disk full: a file-size limit, SIGXFSZ ignored so writes fail with EFBIG.
out=$( (trap '' XFSZ; ulimit -f 150; "$FJ" run "$T/scenes/small.json" -o full.h5 -q) 2>&1 ); rc=$?
[ $rc -eq 3 ] && grep -q 'disk is full' <<<"$out" && [ ! -e full.h5 ] && ok "disk full: exit 3, says so, no file under the output's name ($out)" \
  || bad "disk full: exit $rc: $out; $(ls full.h5* 2>&1)"
# An output another run is writing: a run long enough (1e7 steps, minutes)
# to be still writing when the second starts; it is killed right after.
# (With 4e4 steps the first run could finish first on a fast engine, and
# the second then rightly succeeded.)
sed 's/"measure": 20/"measure": 100000/' "$T/scenes/small.json" > long.json
"$FJ" run long.json -o busy.h5 -q & pid=$!
wait_for busy.h5.part
out=$("$FJ" run "$T/scenes/small.json" -o busy.h5 --force -q 2>&1); rc=$?
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
[ $rc -eq 2 ] && grep -q 'open elsewhere' <<<"$out" && ok "output open in another run: exit 2" || bad "busy output: exit $rc: $out"

# --- checkpoints and kills ---
python3 - "$T/scenes/small.json" ck.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["run"]["measure"] = 300  # 3e4 steps (~1.6 s here): the kills below land well before the end
s["output"]["checkpoint_every"] = 1000
s["analysis"] = {"centreline": {}, "velocity_profile": {}, "contact_changes": {}, "jam": {}, "autocorrelation": {},
                 "spectrum": {}, "flux": {}, "contact_network": {}}
json.dump(s, open(sys.argv[2], "w"))
PY
"$FJ" run ck.json -o full.h5 -q --force || bad "uninterrupted checkpointed run"
same() { h5diff -c --exclude-path /run_info full.h5 "$1" >/dev/null 2>&1; }
# Killed before its first checkpoint: nothing under the output's name;
# --resume starts over.
rm -f k0.h5*
"$FJ" run ck.json -o k0.h5 -q & pid=$!
wait_for k0.h5.part
kill -9 $pid; wait $pid 2>/dev/null
[ ! -e k0.h5 ] && ok "killed early: no file under the output's name" || bad "killed early: k0.h5 exists"
"$FJ" run ck.json -o k0.h5 -q --resume && same k0.h5 && ok "killed early, --resume: identical to the uninterrupted run" \
  || bad "killed early: resume differs"
# Killed after 1, 2, 3 checkpoints (watching the checkpoint's step).
for n in 1 2 3; do
  rm -f k.h5*
  "$FJ" run ck.json -o k.h5 -q & pid=$!
  for _ in $(seq 2000); do
    st=$(h5dump -d /checkpoint/step k.h5.ckpt 2>/dev/null | grep -o '(0): [0-9]*' | grep -o '[0-9]*$')
    if [ -n "$st" ] && [ "$st" -ge $((n * 1000)) ]; then break; fi
    sleep 0.005
  done
  kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
  # 3e4 steps, checkpoints every 10^3: the kill lands well before the end.
  if [ -e k.h5 ]; then bad "kill $n came after the end of the run"; continue; fi
  out=$("$FJ" run ck.json -o k.h5 --resume 2>&1)
  same k.h5 && ok "killed after checkpoint $n, --resume ($(head -1 <<<"$out")): identical" || bad "kill $n: resume differs: $out"
done
# SIGTERM: a clean stop, status interrupted, then --resume completes it.
rm -f t.h5*
"$FJ" run ck.json -o t.h5 -q & pid=$!
wait_for t.h5.ckpt
kill -TERM $pid; wait $pid; rc=$?
st=$(h5dump -a /foamjam_status t.h5 2>/dev/null | grep -o '"[a-z]*"' | head -1)
[ $rc -eq 130 ] && [ "$st" = '"interrupted"' ] && ok "SIGTERM: exit 130, status interrupted" || bad "SIGTERM: exit $rc, status $st"
"$FJ" run ck.json -o t.h5 -q --resume && same t.h5 && [ ! -e t.h5.ckpt ] && ok "SIGTERM, --resume: identical, checkpoint removed" \
  || bad "SIGTERM resume differs or left its checkpoint"
# Sheared walls: the walls' positions and the list's record of them, and
# the shear analysis, survive a kill: the resumed run is identical.
python3 - "$ROOT/sweeps/geometry/couette_base.json" cu.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["geometry"]["N"] = 300
s["domain"]["speed"] = 0.5
s["run"] = {"transient": 50, "measure": 250}
s["output"]["checkpoint_every"] = 1000
json.dump(s, open(sys.argv[2], "w"))
PY
# killed_then_resumed TAG WHAT: TAG.json run whole into TAGfull.h5, then
# killed with SIGKILL after its checkpoint at step 2000 and resumed: the
# two files must be identical (run_info aside).
killed_then_resumed() {
  local t=$1 what=$2 st pid
  "$FJ" run "$t.json" -o "${t}full.h5" -q --force || bad "uninterrupted $what run"
  rm -f "$t.h5"*
  "$FJ" run "$t.json" -o "$t.h5" -q & pid=$!
  for _ in $(seq 2000); do
    st=$(h5dump -d /checkpoint/step "$t.h5.ckpt" 2>/dev/null | grep -o '(0): [0-9]*' | grep -o '[0-9]*$')
    if [ -n "$st" ] && [ "$st" -ge 2000 ]; then break; fi
    sleep 0.005
  done
  kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
  if [ -e "$t.h5" ]; then bad "$what kill came after the end of the run"
  else
    "$FJ" run "$t.json" -o "$t.h5" -q --resume && h5diff -c --exclude-path /run_info "${t}full.h5" "$t.h5" >/dev/null 2>&1 \
      && ok "$what: killed after a checkpoint, --resume: identical" || bad "$what: resume differs"
  fi
}
killed_then_resumed cu "sheared walls"
# Lees-Edwards: the images' offset and the list's boundary pairs survive
# a kill: the resumed run is identical.
python3 - "$ROOT/sweeps/geometry/bulk_shear_base.json" le.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["geometry"]["N"] = 300
s["domain"]["shear_rate"] = s["prepare"]["shear_rate"] = 0.02
s["run"] = {"transient": 50, "measure": 250}
s["output"]["checkpoint_every"] = 1000
json.dump(s, open(sys.argv[2], "w"))
PY
killed_then_resumed le "Lees-Edwards"
# A hopper's sink and reinsertion: the bubbles removed, the queue and the
# outlet's log survive a kill: the resumed run is identical.
for outlet in sink reinsert; do
  python3 - "$ROOT/sweeps/geometry/hopper_base.json" "ho_$outlet.json" "$outlet" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["geometry"]["N"] = 300
s["domain"]["outlet"] = sys.argv[3]
s["run"] = {"transient": 0, "measure": 150}
s["output"]["checkpoint_every"] = 1000
s["output"]["frames_every"] = 2000
json.dump(s, open(sys.argv[2], "w"))
PY
  killed_then_resumed "ho_$outlet" "hopper, $outlet outlet"
done
# A complete output is left alone; a checkpoint of another scene is refused.
out=$("$FJ" run ck.json -o t.h5 --resume 2>&1); rc=$?
[ $rc -eq 0 ] && grep -q 'complete already' <<<"$out" && ok "resume of a complete run: nothing to do" || bad "resume complete: $rc $out"
rm -f x.h5*
"$FJ" run ck.json -o x.h5 -q & pid=$!
wait_for x.h5.ckpt
kill -9 $pid; wait $pid 2>/dev/null
sed 's/"seed": 5/"seed": 6/' ck.json > other.json
out=$("$FJ" run other.json -o x.h5 --resume 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'another scene' <<<"$out" && ok "resume with another scene: refused" || bad "resume other scene: $rc $out"

# A broken checkpoint: refused with a message, not a crash.
rm -f y.h5*
printf 'junk' > y.h5.ckpt
out=$("$FJ" run ck.json -o y.h5 --resume 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'not a readable foamjam checkpoint' <<<"$out" && ok "resume from a broken checkpoint: exit 2" || bad "broken checkpoint: $rc $out"
# Disk full after a few checkpoints: the checkpoint survives, and --resume
# (with room again) completes the run bit-identically. (Light analyses, so
# a checkpoint is about the size of the output: the limit is per file.)
python3 - ck.json ck2.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["analysis"] = {"centreline": {}, "jam": {}}
json.dump(s, open(sys.argv[2], "w"))
PY
"$FJ" run ck2.json -o full2.h5 -q --force || bad "uninterrupted ck2 run"
rm -f z.h5*
lim=$(( $(stat -c %s full2.h5) / 1024 * 95 / 100 ))   # 95 % of the final size, in KiB
out=$( (trap '' XFSZ; ulimit -f $lim; "$FJ" run ck2.json -o z.h5 -q) 2>&1 ); rc=$?
if [ $rc -eq 3 ] && [ -e z.h5.ckpt ] && [ ! -e z.h5 ]; then
  "$FJ" run ck2.json -o z.h5 -q --resume && h5diff -c --exclude-path /run_info full2.h5 z.h5 >/dev/null \
    && ok "disk full mid-run: checkpoint kept, --resume completes identically" || bad "disk full then resume: differs"
else bad "disk full mid-run: exit $rc, $(ls z.h5* 2>&1 | tr '\n' ' '): $out"; fi

exit $fail
