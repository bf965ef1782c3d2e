#!/usr/bin/env bash
# Interrupts and resumes (issue 29): SIGINT in each long stage stops the
# command within a few seconds (each loop polls at least every ~0.05 s of
# work) with exit status 130, keeping what was written:
#  - FIRE of a 30000-bubble packing near phi_c (~10 s of minimisation;
#    a 1-step run, where the signal used to be lost): no output is left;
#  - a run without checkpoints: status interrupted, the message says that
#    --resume would start over; --resume refuses to replace the file
#    (exit 2, one line) and starts over with --force;
#  - a run with checkpoints: the message names the checkpoint's step; the
#    resumed run reports no preparation and the rate of its own steps;
#  - an unjamming probe: the probes finished before it are kept;
#  - a ramp stage: the jam phase and the finished stages are kept;
#  - a compress bisection: the states minimised before it are kept;
#  - a sweep whose second job is in FIRE: the merged file keeps the first.
# (SIGINT during a sweep's merge: tests/cli/test_sweep.sh, on its 5000 jobs.)
# Every command runs under `timeout -s KILL`, so a signal that is not
# honoured fails the test instead of hanging it.
set -u
FJ=$(readlink -f "$1"); T=$(readlink -f "$2")
. "$(dirname "$0")/lib.sh"
cd "$W"
# wait_for FILE: until FILE exists (at most ~10 s).
wait_for() { for _ in $(seq 2000); do [ -e "$1" ] && return 0; sleep 0.005; done; return 1; }
# stop PID: SIGINT, then wait for it; rc = its exit status, ms = how long
# it took to exit after the signal.
stop() {
  local t0; t0=$(date +%s%N)
  kill -INT "$1"; wait "$1"; rc=$?
  ms=$(( ($(date +%s%N) - t0) / 1000000 ))
}
status() { h5dump -a /foamjam_status "$1" 2>/dev/null | grep -o '"[a-z]*"' | tr -d '"' | head -1; }
# length FILE DATASET: its number of values (empty: no such dataset).
length() {
  h5dump -H -d "$2" "$1" 2>/dev/null | grep -m1 -o 'DATASPACE  SIMPLE { ( [0-9]*\|DATASPACE  NULL' \
    | sed 's/.*NULL/0/; s/.*( //'
}
LIMIT=3000  # ms from the signal to the exit
# One thread: where other work shares the cores, an OpenMP team waits at
# every barrier for a descheduled thread and a stop can take seconds; the
# polls themselves are outside the parallel regions.
T1="--threads 1"

# --- FIRE: a 1-step run of 30000 bubbles at phi = 0.842 ---
write_base base.json
timeout -s KILL 60 "$FJ" run base.json -o f.h5 --set geometry.N=30000 --set geometry.phi=0.842 --steps 1 -q $T1 2>f.err & pid=$!
sleep 1.5
stop $pid
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ ! -e f.h5 ] && [ ! -e f.h5.part ] \
   && grep -q 'preparation: the FIRE minimisation was interrupted at iteration [0-9]* of at most' f.err \
   && grep -q 'nothing was written' f.err; then ok "SIGINT in FIRE: exit 130 after $ms ms, no output: $(cat f.err)"
else bad "SIGINT in FIRE: exit $rc after $ms ms, $(ls f.h5* 2>&1 | tr '\n' ' '): $(cat f.err)"; fi

# --- a run without checkpoints (1e7 steps: minutes uninterrupted) ---
sed 's/"measure": 20/"measure": 100000/' "$T/scenes/small.json" > long.json
timeout -s KILL 60 "$FJ" run long.json -o n.h5 -q $T1 2>n.err & pid=$!
wait_for n.h5.part; sleep 0.5
stop $pid
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ "$(status n.h5)" = interrupted ] && [ ! -e n.h5.part ] \
   && grep -q 'n.h5 keeps everything written up to it (status interrupted); there is no checkpoint (output.checkpoint_every is 0), so --resume would start over from step 0, and it replaces n.h5 only with --force' n.err
then ok "SIGINT in a run without checkpoints: exit 130 after $ms ms, status interrupted, says --resume would start over"
else bad "SIGINT in a run without checkpoints: exit $rc after $ms ms, status $(status n.h5): $(cat n.err)"; fi
cp n.h5 n_before.h5
out=$("$FJ" run long.json -o n.h5 --resume 2>&1); rc=$?
if [ $rc -eq 2 ] && [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] && cmp -s n.h5 n_before.h5 \
   && grep -q '^foamjam: error: --resume: got "n.h5" (status interrupted); there is no checkpoint n.h5.ckpt to continue from, so --resume would start over from step 0 and replace it: add --force' <<<"$out"
then ok "--resume without a checkpoint: refused, file untouched ($out)"
else bad "--resume without a checkpoint: exit $rc: $out"; fi
out=$("$FJ" run long.json -o n.h5 --resume --force --steps 200 2>&1); rc=$?
if [ $rc -eq 0 ] && [ "$(status n.h5)" = complete ] && grep -q '^no checkpoint n.h5.ckpt: started over from step 0' <<<"$out"; then
  ok "--resume --force without a checkpoint: started over, complete"
else bad "--resume --force without a checkpoint: exit $rc: $out"; fi

# --- a run with checkpoints, interrupted after the one at step >= 40000 of 60000 ---
python3 - "$T/scenes/small.json" ck.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["run"]["measure"] = 600  # 6e4 steps
s["output"]["checkpoint_every"] = 10000
json.dump(s, open(sys.argv[2], "w"))
PY
timeout -s KILL 60 "$FJ" run ck.json -o c.h5 -q $T1 2>c.err & pid=$!
for _ in $(seq 4000); do
  st=$(h5dump -d /checkpoint/step c.h5.ckpt 2>/dev/null | grep -o '(0): [0-9]*' | grep -o '[0-9]*$')
  [ -n "$st" ] && [ "$st" -ge 40000 ] && break
  sleep 0.005
done
stop $pid
k=$(grep -o 'run again with --resume to continue from step [0-9]*' c.err | grep -o '[0-9]*$')
ck=$(h5dump -d /checkpoint/step c.h5.ckpt 2>/dev/null | grep -o '(0): [0-9]*' | grep -o '[0-9]*$')
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ "$(status c.h5)" = interrupted ] && [ -n "$k" ] && [ "$k" = "$ck" ] \
   && [ "$k" -ge 40000 ] && grep -q "(the checkpoint c.h5.ckpt)" c.err; then
  ok "SIGINT in a run with checkpoints: exit 130 after $ms ms, says --resume continues from step $k"
else bad "SIGINT with checkpoints: exit $rc after $ms ms, status $(status c.h5), step '$k' vs checkpoint '$ck': $(cat c.err)"; fi
out=$("$FJ" run ck.json -o c.h5 --resume $T1 2>/dev/null); rc=$?
# The rate of this process's steps: (60000 - ck) steps of 300 bubbles over
# the loop's time (/run_info/step_seconds); all 60000 steps over that time
# would be 60000 / (60000 - ck) >= 3 times as much.
rate=$(grep -o '([0-9.e+]* bubble-steps/s)' <<<"$out" | grep -o '[0-9][0-9.e+]*')
ss=$(h5dump -a /run_info/step_seconds c.h5 2>/dev/null | grep -o '(0): [0-9.e+-]*' | grep -o '[0-9][0-9.e+-]*$')
want=$(python3 -c "print(($((60000 - ${ck:-0})) * 300) / $ss)" 2>/dev/null)
if [ $rc -eq 0 ] && [ "$(status c.h5)" = complete ] && grep -q "resumed from step $k, no preparation: this process ran steps $((k + 1)) to 60000" <<<"$out" \
   && ! grep -q 'FIRE' <<<"$out" && python3 -c "import sys; sys.exit(abs($rate / $want - 1) > 0.01)" 2>/dev/null; then
  ok "resumed run reports its own work: no preparation, steps $((k + 1))-60000, $rate bubble-steps/s"
else bad "resumed run's report (rate $rate, expected $want): exit $rc: $out"; fi

# --- an unjamming probe: the first probes (F_d = 0.01, 0.02, ...) jam within
# ~2000 steps, the first that flows runs 5e5 steps (seconds) ---
python3 - "$T/scenes/small.json" uj.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["forces"]["drive"]["F_d"] = 0.01
s["run"] = {"transient": 0, "measure": 5000}
json.dump(s, open(sys.argv[2], "w"))
PY
timeout -s KILL 60 "$FJ" unjam uj.json -o u.h5 --criterion first $T1 2>u.err & pid=$!
wait_for u.h5; sleep 2.5
stop $pid
n=$(grep -o 'keeps the [0-9]* probes\? finished before it' u.err | grep -o '[0-9]*')
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ "$(status u.h5)" = interrupted ] && [ -n "$n" ] \
   && [ "$(length u.h5 /analysis/unjamming/F_d)" = "$n" ] && grep -q 'unjamming probe at F_d = [0-9.]*: interrupted at step' u.err \
   && grep -q 'does not resume' u.err; then ok "SIGINT in an unjamming probe: exit 130 after $ms ms, $n finished probes kept: $(cat u.err)"
else bad "SIGINT in an unjamming probe: exit $rc after $ms ms, status $(status u.h5), $(length u.h5 /analysis/unjamming/F_d) probes in the file: $(cat u.err)"; fi

# --- a ramp stage: it jams at F_d = 0.01 within ~2000 steps, then stages of
# 2e5 steps ---
python3 - "$T/scenes/small.json" rp.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["forces"]["drive"]["F_d"] = 0.01
s["run"] = {"transient": 0, "measure": 100}
json.dump(s, open(sys.argv[2], "w"))
PY
timeout -s KILL 60 "$FJ" ramp rp.json -o r.h5 --step 0.0001 --duration 2000 --max-drive 1 $T1 2>r.err & pid=$!
wait_for r.h5; sleep 1.5
stop $pid
# (On a slow machine, a sanitizer build say, the signal may still land in
# the jam phase: then the file has no verdict yet.)
jf=$(h5dump -a /analysis/ramp/jammed_first r.h5 2>/dev/null | grep -o '(0): [0-9]' | grep -o '[0-9]$')
ns=$(grep -o 'keeps the jam phase and the [0-9]* stages\? finished before it' r.err | grep -o '[0-9]*')
if grep -q 'ramp stage F_d = [0-9.]*: interrupted at step' r.err; then kept=$([ "$jf" = 1 ] && [ "$(length r.h5 /analysis/ramp/F_d)" = "$ns" ] && echo yes)
else kept=$(grep -q 'ramp: interrupted at step.*keeps the prepared packing (the jam phase had not ended)' r.err && [ -z "$jf" ] && echo yes); fi
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ "$(status r.h5)" = interrupted ] && [ "$kept" = yes ]; then
  ok "SIGINT in a ramp: exit 130 after $ms ms, what finished kept: $(cat r.err)"
else bad "SIGINT in a ramp: exit $rc after $ms ms, status $(status r.h5), jammed_first '$jf', $(length r.h5 /analysis/ramp/F_d) stages in the file: $(cat r.err)"; fi

# --- a compress bisection of 4000 bubbles (~60 s of minimisations): the
# states minimised before the signal are kept ---
cat > cb.json <<'JSON'
{"seed": 1, "domain": {"kind": "periodic_box"}, "geometry": {"N": 4000, "phi": 0.8, "aspect": 1, "radii": "bidisperse"},
 "forces": {"repulsion": {}}, "prepare": {"tolerance": 1e-12}}
JSON
timeout -s KILL 60 "$FJ" compress cb.json -o cb.h5 $T1 2>cb.err & pid=$!
wait_for cb.h5; sleep 2
stop $pid
n=$(grep -o 'keeps the [0-9]* states minimised before it' cb.err | grep -o '[0-9]*')
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ "$(status cb.h5)" = interrupted ] && [ -n "$n" ] \
   && [ "$(length cb.h5 /analysis/compression/phi)" = "$n" ]; then ok "SIGINT in a compress bisection: exit 130 after $ms ms, $n states kept"
else bad "SIGINT in compress: exit $rc after $ms ms, status $(status cb.h5), $(length cb.h5 /analysis/compression/phi) states: $(cat cb.err)"; fi

# --- a sweep: job 0 (150 bubbles) finishes, job 1 (30000) is in FIRE ---
cat > sw.json <<'JSON'
{"base": "base.json", "jobs": [{"geometry.phi": 0.842}, {"geometry.N": 30000, "geometry.phi": 0.842}]}
JSON
timeout -s KILL 60 "$FJ" sweep sw.json -o sw.h5 $T1 2>sw.err >/dev/null & pid=$!
wait_for sw.h5.jobs/job_00000.h5; sleep 1
stop $pid
j0=$(h5dump -a /jobs/job_00000/foamjam_status sw.h5 2>/dev/null | grep -o '"[a-z]*"' | tr -d '"' | head -1)
if [ $rc -eq 130 ] && [ $ms -lt $LIMIT ] && [ "$(status sw.h5)" = incomplete ] && [ "$j0" = complete ] \
   && [ "$(h5ls sw.h5/jobs 2>/dev/null | wc -l)" -eq 1 ] && ! ls sw.h5.jobs/job_00001* >/dev/null 2>&1 \
   && grep -q 'stopped with 1 of 2 jobs finished' sw.err; then ok "SIGINT in a sweep job's FIRE: exit 130 after $ms ms, the finished job merged"
else bad "SIGINT in a sweep job's FIRE: exit $rc after $ms ms, status $(status sw.h5), job 0 '$j0', $(ls sw.h5.jobs): $(cat sw.err)"; fi

exit $fail
