#!/usr/bin/env bash
# MPI sweep: mpirun -np 2 (one dispatcher, one worker) and -np 3 give job
# files identical to a single-process sweep, and the same summary.
set -u
FJ=$1
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
fail=0
cat > "$W/base.json" <<'JSON'
{"geometry": {"N": 150, "aspect": 3}, "forces": {"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {},
 "viscous_extended": {}, "drive": {"F_d": 0.1}}, "run": {"transient": 5, "measure": 25},
 "output": {"frames_every": 1000}, "analysis": {"centreline": {}, "jam": {}}}
JSON
cat > "$W/s.json" <<'JSON'
{"kind": "run", "base": "base.json", "axes": {"forces.attraction.alpha": [0, 1], "forces.drive.F_d": [0.05, 0.1, 0.15]}, "seeds": 2}
JSON
"$FJ" sweep "$W/s.json" -o "$W/plain.h5" -q || { echo "FAIL: plain sweep"; exit 1; }
cut -d, -f1-9 "$W/plain.csv" > "$W/plain.cut"
for np in 2 3; do
  mpirun -np $np --oversubscribe "$FJ" sweep "$W/s.json" -o "$W/mpi$np.h5" -q --threads 1 >"$W/log$np" 2>&1
  rc=$?
  same=1
  for f in "$W"/plain.h5.jobs/*.h5; do
    h5diff --exclude-path /run_info "$f" "$W/mpi$np.h5.jobs/$(basename "$f")" >/dev/null || same=0
  done
  cut -d, -f1-9 "$W/mpi$np.csv" > "$W/mpi.cut" 2>/dev/null || same=0
  cmp -s "$W/plain.cut" "$W/mpi.cut" || same=0
  if [ $rc -eq 0 ] && [ $same -eq 1 ]; then echo "ok: mpirun -np $np: identical job files and summary"
  else echo "FAIL: mpirun -np $np: rc $rc same $same: $(tail -3 "$W/log$np")"; fail=1; fi
done
exit $fail
