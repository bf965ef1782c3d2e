#!/usr/bin/env bash
# Sweep runner: expansion and validation, identical results at 1 and 2
# threads, SIGKILL then --resume equal to an uninterrupted run, a failed
# job recorded without stopping the others.
set -u
FJ=$1; T=$2
. "$(dirname "$0")/lib.sh"
write_base "$W/base.json"
cat > "$W/s.json" <<'JSON'
{"kind": "run", "base": "base.json", "axes": {"forces.attraction.alpha": [0, 1], "forces.drive.F_d": {"from": 0.05, "to": 0.15, "step": 0.05}}, "seeds": 2}
JSON
out=$("$FJ" sweep "$W/s.json" --dry-run 2>&1); rc=$?
n=$(grep -c '^  job_' <<<"$out")
first=$(grep '^  job_00000' <<<"$out"); last=$(grep '^  job_00011' <<<"$out")
if [ $rc -eq 0 ] && [ "$n" -eq 12 ] && grep -q 'alpha=0  forces.drive.F_d=0.05  seed=1' <<<"$first" \
   && grep -q 'alpha=1  forces.drive.F_d=0.15  seed=2' <<<"$last"; then ok "dry-run: 2 x 3 x 2 jobs, last axis and seeds fastest"
else bad "dry-run: $rc $n $first / $last"; fi
[ ! -e "$W/s.h5" ] && ok "dry-run writes nothing" || bad "dry-run wrote output"
# Generated packings are minimised first, which the step count leaves out.
grep -q '^not in the estimate: 12 of the jobs first minimise their packing' <<<"$out" \
  && ok "dry-run: says the jobs' FIRE minimisation is not in the estimate" || bad "dry-run: no word on the minimisation: $out"
# A job list is held compactly: 10^6 jobs dry-run in well under 1 GB.
cat > "$W/million.json" <<EOF
{"base": {"geometry": {"N": 60, "aspect": 1.5}}, "axes": {"F_d": {"from": 0.01, "to": 1.0, "step": 0.01}}, "seeds": 10000}
EOF
mem=$( { /usr/bin/time -f "%M" "$FJ" sweep "$W/million.json" --dry-run > "$W/million.txt"; } 2>&1 | tail -1)
n=$(grep -c '^  job_' "$W/million.txt")
if [ "$n" = 1000000 ] && grep -q '^  job_999999  F_d=1.0  seed=10000 ' "$W/million.txt" && [ "$mem" -lt 1000000 ]; then
  ok "dry-run of 10^6 jobs: all listed, last is F_d=1 seed=10000, peak ${mem} KB"
else bad "dry-run of 10^6 jobs: $n jobs, peak $mem KB, last: $(tail -2 "$W/million.txt" | head -1)"; fi
rm -f "$W/million.txt"

expect_bad() {  # NAME SWEEP PATTERN
  printf '%s' "$2" > "$W/bad.json"
  out=$("$FJ" sweep "$W/bad.json" -o "$W/bad.h5" 2>&1); rc=$?
  if [ $rc -eq 2 ] && grep -q -- "$3" <<<"$out" && [ ! -e "$W/bad.h5" ] && [ ! -e "$W/bad.h5.jobs" ]; then ok "$1"
  else bad "$1: $rc $out"; fi
}
expect_bad unknown-key '{"base": "base.json", "axis": {}}' 'sweep.axis'
expect_bad bad-kind '{"base": "base.json", "kind": "walk"}' 'sweep.kind'
expect_bad bad-range '{"base": "base.json", "axes": {"forces.drive.F_d": {"from": 1, "to": 0, "step": 0.1}}}' 'sweep.axes.forces.drive.F_d.to'
expect_bad bad-job-field '{"base": "base.json", "axes": {"forces.drive.F_x": [1]}}' 'sweep job 0: forces.drive.F_x'
expect_bad bad-job-value '{"base": "base.json", "jobs": [{"seed": 1}, {"geometry.phi": 7}]}' 'sweep job 1: geometry.phi'
expect_bad missing-base '{"base": "nope.json"}' 'nope.json'

# Short axis names stand for the full fields.
printf '%s' '{"base": "base.json", "axes": {"alpha": [0.25], "F_d": {"from": 0.1, "to": 0.2, "step": 0.1}}}' > "$W/short.json"
out=$("$FJ" sweep "$W/short.json" --dry-run 2>&1)
grep -q 'job_00001  alpha=0.25  F_d=0.2' <<<"$out" && ok "short axis names" || bad "short axis names: $out"

# 1 vs 2 threads: every job file identical (run_info excluded).
"$FJ" sweep "$W/s.json" -o "$W/t1.h5" --threads 1 -q || bad "sweep t1"
"$FJ" sweep "$W/s.json" -o "$W/t2.h5" --threads 2 -q || bad "sweep t2"
same=1
for f in "$W"/t1.h5.jobs/*.h5; do
  h5diff --exclude-path /run_info "$f" "$W/t2.h5.jobs/$(basename "$f")" >/dev/null || same=0
done
cmp -s "$W/t1.csv" "$W/t2.csv" || { cut -d, -f1-9 "$W/t1.csv" > "$W/a"; cut -d, -f1-9 "$W/t2.csv" > "$W/b"; cmp -s "$W/a" "$W/b" || same=0; }
[ $same -eq 1 ] && ok "sweep results identical at 1 and 2 threads" || bad "sweep results differ between thread counts"
n=$(h5ls "$W/t1.h5/jobs" | wc -l)
[ "$n" -eq 12 ] && ok "merged file holds 12 jobs" || bad "merged file holds $n jobs"

# SIGKILL in the middle, then --resume: the same results as uninterrupted.
# Kill once some but not all job files exist (poll, up to 20 s).
"$FJ" sweep "$W/s.json" -o "$W/k.h5" --threads 2 -q & pid=$!
for i in $(seq 1 400); do
  c=$(ls "$W"/k.h5.jobs/*.h5 2>/dev/null | wc -l)
  [ "$c" -ge 3 ] && break
  sleep 0.05
done
kill -KILL $pid 2>/dev/null; wait $pid 2>/dev/null
done_before=$(ls "$W"/k.h5.jobs/*.h5 2>/dev/null | wc -l)
[ "$done_before" -lt 12 ] && [ "$done_before" -ge 1 ] && ok "SIGKILL landed mid-sweep ($done_before of 12 jobs finished)" \
  || bad "SIGKILL did not land mid-sweep ($done_before of 12 finished)"
[ ! -e "$W/k.h5" ] && ok "no merged file from a killed sweep" || bad "a killed sweep left a merged file"
out=$("$FJ" sweep "$W/s.json" -o "$W/k.h5" 2>&1); rc=$?
[ $rc -eq 2 ] && ok "restart without --resume is refused" || bad "restart without --resume: $rc"
"$FJ" sweep "$W/s.json" -o "$W/k.h5" --resume -q; rc=$?
same=1
for f in "$W"/t1.h5.jobs/*.h5; do
  h5diff --exclude-path /run_info "$f" "$W/k.h5.jobs/$(basename "$f")" >/dev/null || same=0
done
ls "$W"/k.h5.jobs/*.tmp >/dev/null 2>&1 && same=0
[ $rc -eq 0 ] && [ $same -eq 1 ] && ok "killed after $done_before jobs, resumed: identical to an uninterrupted sweep" || bad "resume: rc $rc same $same"

# SIGINT: a clean stop with a message, exit 130, an "incomplete" merged file.
"$FJ" sweep "$W/s.json" -o "$W/i.h5" --threads 2 -q 2>"$W/i.err" & pid=$!
for i in $(seq 1 400); do
  c=$(ls "$W"/i.h5.jobs/*.h5 2>/dev/null | wc -l)
  [ "$c" -ge 2 ] && break
  sleep 0.05
done
kill -INT $pid; wait $pid; rc=$?
st=$(h5dump -a /foamjam_status "$W/i.h5" 2>/dev/null | grep '(0)')
if [ $rc -eq 130 ] && grep -q 'resume' "$W/i.err" && grep -q incomplete <<<"$st"; then ok "SIGINT stops cleanly (130, incomplete file, message)"
elif [ $rc -eq 0 ]; then ok "SIGINT arrived after the last job (sweep complete)"
else bad "SIGINT: rc $rc, status '$st', $(cat "$W/i.err")"; fi

# A failing job (unstable: tiny mass) is recorded; the others finish; exit 3.
cat > "$W/f.json" <<'JSON'
{"base": "base.json", "jobs": [{"seed": 1}, {"dynamics.mass": 0.001}, {"seed": 2}]}
JSON
out=$("$FJ" sweep "$W/f.json" -o "$W/f.h5" -q 2>&1); rc=$?
col=$(head -1 "$W/f.csv" | tr ',' '\n' | grep -n '^status$' | cut -d: -f1)
st=$(cut -d, -f"${col:-1}" "$W/f.csv" | tr '\n' ' ')
if [ $rc -eq 3 ] && [ "$st" = "status complete failed complete " ] && grep -q 'raise dynamics.mass' "$W/f.csv"; then ok "failed job isolated and recorded"
else bad "failed job: rc $rc statuses '$st'"; fi

# A per-job wall-time limit: the long job (20000 tau, ~10 s) is stopped and recorded
# failed with the reason "timeout", the short ones complete; --resume skips
# it, --resume --retry-failed runs it again.
cat > "$W/tl.json" <<'JSON'
{"base": "base.json", "job_time_limit": 1, "jobs": [{"seed": 1}, {"run.measure": 20000, "analysis.jam.stop": false}, {"seed": 2}]}
JSON
out=$("$FJ" sweep "$W/tl.json" -o "$W/tl.h5" --threads 2 2>&1); rc=$?
col=$(head -1 "$W/tl.csv" | tr ',' '\n' | grep -n '^status$' | cut -d: -f1)
st=$(cut -d, -f"${col:-1}" "$W/tl.csv" | tr '\n' ' ')
if [ $rc -eq 3 ] && [ "$st" = "status complete failed complete " ] && grep -q 'job_00001.*timeout: the job ran longer than its limit of 1 s' "$W/tl.csv"; then
  ok "job_time_limit: the long job fails with timeout, the others complete"
else bad "job_time_limit: rc $rc statuses '$st': $(cat "$W/tl.csv")"; fi
out=$("$FJ" sweep "$W/tl.json" -o "$W/tl.h5" --resume 2>&1)
grep -q '0 run now' <<<"$out" && ok "--resume skips the timed-out job" || bad "--resume after timeout: $out"
out=$("$FJ" sweep "$W/tl.json" -o "$W/tl.h5" --resume --retry-failed 2>&1)
grep -q '1 run now' <<<"$out" && ok "--resume --retry-failed runs it again" || bad "--retry-failed: $out"
out=$("$FJ" sweep "$W/tl.json" -o "$W/tl2.h5" --retry-failed 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- '--retry-failed' <<<"$out" && ok "--retry-failed without --resume refused" || bad "--retry-failed alone: $rc $out"
expect_bad bad-time-limit '{"base": "base.json", "job_time_limit": -1}' 'sweep.job_time_limit'

# keep_job_files false: the job files go once the merge is verified; the
# merged file keeps every job; --resume then has nothing to do.
printf '%s' '{"base": "base.json", "keep_job_files": false, "jobs": [{"seed": 1}, {"seed": 2}]}' > "$W/drop.json"
"$FJ" sweep "$W/drop.json" -o "$W/drop.h5" -q; rc=$?
out=$("$FJ" sweep "$W/drop.json" -o "$W/drop.h5" --resume 2>&1); rc2=$?
if [ $rc -eq 0 ] && [ ! -e "$W/drop.h5.jobs" ] && [ "$(h5ls "$W/drop.h5/jobs" | wc -l)" -eq 2 ] && [ $rc2 -eq 0 ] && grep -q '0 run now' <<<"$out"; then
  ok "keep_job_files false: job files removed after a verified merge, resume has nothing to do"
else bad "keep_job_files: rc $rc/$rc2, $(ls "$W" | grep drop), $out"; fi

# ... but not when a job failed: its file stays for --resume --retry-failed.
printf '%s' '{"base": "base.json", "keep_job_files": false, "jobs": [{"seed": 1}, {"dynamics.mass": 0.001}]}' > "$W/dropf.json"
"$FJ" sweep "$W/dropf.json" -o "$W/dropf.h5" -q 2>/dev/null; rc=$?
[ $rc -eq 3 ] && [ -e "$W/dropf.h5.jobs/job_00001.h5" ] && ok "keep_job_files false keeps the files of a sweep with a failed job" || bad "keep_job_files with a failure: rc $rc, $(ls "$W/dropf.h5.jobs" 2>&1)"

# Scale: 5000 tiny jobs complete and merge (the summary table is a dataset:
# as an HDF5 attribute it failed beyond ~1500 jobs, its 64 KB limit), the
# CSV has a row per job, and analyze reads the merged file.
cat > "$W/tiny.json" <<'JSON'
{"geometry": {"N": 40, "aspect": 1.5}, "forces": {"repulsion": {}, "viscous": {}, "drive": {"F_d": 0.1}},
 "run": {"transient": 0, "measure": 0.05}, "output": {"frames_every": 0}, "prepare": {"minimize": false}}
JSON
# FOAMJAM_SCALE_JOBS lowers the count for the sanitizer run (scripts/sanitize.sh),
# whose per-file HDF5 cost is ~10x; the Release suite runs the full 5000.
NJ=${FOAMJAM_SCALE_JOBS:-5000}
printf '%s' '{"base": "tiny.json", "axes": {"forces.drive.F_d": [0.1, 0.2]}, "seeds": '$((NJ / 2))'}' > "$W/many.json"
"$FJ" sweep "$W/many.json" -o "$W/many.h5" --threads 2 -q; rc=$?
rows=$(($(wc -l < "$W/many.csv") - 1))
an=$("$FJ" analyze "$W/many.h5" 2>&1); arc=$?
last=$(printf 'job_%05d' $((NJ - 1)))
if [ $rc -eq 0 ] && [ "$rows" -eq "$NJ" ] && [ $arc -eq 0 ] && grep -q "$last 0.2 .*$((NJ / 2)) *complete" <<<"$an" \
   && [ "$(h5ls "$W/many.h5/jobs" | wc -l)" -eq "$NJ" ]; then ok "$NJ jobs: complete, $NJ CSV rows, analyze reads the merged file"
else bad "$NJ jobs: rc $rc, $rows rows, analyze $arc: $(tail -3 <<<"$an")"; fi
# SIGKILL during the merge (a --resume re-merges the finished jobs): the
# merged file under its name is untouched, and the next --resume merges to
# the same bits (no object time stamps in foamjam's files).
cp "$W/many.h5" "$W/many_ref.h5"
"$FJ" sweep "$W/many.json" -o "$W/many.h5" --resume -q & pid=$!
for i in $(seq 1 600); do [ -e "$W/many.h5.tmp" ] && break; sleep 0.02; done
in_merge=0; [ -e "$W/many.h5.tmp" ] && in_merge=1
kill -KILL $pid 2>/dev/null; wait $pid 2>/dev/null
# SIGINT during the merge (the killed merge's .tmp removed first, to see
# when the next one starts): it stops before the next job's copy, exit
# 130, the merged file under its name untouched, no .tmp left, every job
# file kept.
rm -f "$W/many.h5.tmp"
"$FJ" sweep "$W/many.json" -o "$W/many.h5" --resume -q 2>"$W/mi.err" & pid=$!
for i in $(seq 1 600); do [ -e "$W/many.h5.tmp" ] && break; sleep 0.02; done
in_int=0; [ -e "$W/many.h5.tmp" ] && in_int=1
t0=$(date +%s%N); kill -INT $pid; wait $pid; irc=$?; ms=$(( ($(date +%s%N) - t0) / 1000000 ))
if [ $in_int -eq 1 ] && [ $irc -eq 130 ] && [ $ms -lt 3000 ] && cmp -s "$W/many.h5" "$W/many_ref.h5" && [ ! -e "$W/many.h5.tmp" ] \
   && [ "$(ls "$W"/many.h5.jobs/*.h5 | wc -l)" -eq "$NJ" ] && grep -q 'interrupted while merging the job files' "$W/mi.err"; then
  ok "SIGINT during the merge: exit 130 after $ms ms, merged file untouched, job files kept"
else bad "SIGINT during the merge: in_merge $in_int, exit $irc after $ms ms: $(cat "$W/mi.err")"; fi
"$FJ" sweep "$W/many.json" -o "$W/many.h5" --resume -q; rc=$?
if [ $in_merge -eq 1 ] && [ $rc -eq 0 ] && cmp -s "$W/many.h5" "$W/many_ref.h5"; then ok "SIGKILL and SIGINT during the merge, --resume: the same bits"
else bad "kill during merge: in_merge $in_merge, rc $rc, $(cmp "$W/many.h5" "$W/many_ref.h5" 2>&1)"; fi
# Every sweep the project ships expands and validates (every job's scene).
# And every scene it ships validates.
n=0; m=0; broken=""
for f in "$T"/../sweeps/*.json "$T"/../sweeps/*/*.json; do
  if grep -q '"axes"\|"jobs"' "$f"; then
    n=$((n + 1))
    "$FJ" sweep "$f" --dry-run >/dev/null 2>"$W/dry.err" || broken="$broken $f: $(cat "$W/dry.err")"
  else
    m=$((m + 1))
    "$FJ" validate "$f" >/dev/null 2>"$W/dry.err" || broken="$broken $f: $(cat "$W/dry.err")"
  fi
done
if [ -z "$broken" ] && [ $n -gt 20 ] && [ $m -gt 3 ]; then ok "every shipped sweep expands and validates ($n files), every shipped scene validates ($m)"
else bad "shipped sweeps ($n) and scenes ($m):$broken"; fi
exit $fail
