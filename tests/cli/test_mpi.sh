#!/usr/bin/env bash
# MPI sweep: mpirun -np 2 (one dispatcher, one worker) and -np 3 give job
# files identical to a single-process sweep, and the same summary.
set -u
FJ=$1
. "$(dirname "$0")/lib.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
write_base "$W/base.json"
cat > "$W/s.json" <<'JSON'
{"kind": "run", "base": "base.json", "axes": {"forces.attraction.alpha": [0, 1], "forces.drive.F_d": [0.05, 0.1, 0.15]}, "seeds": 2}
JSON
"$FJ" sweep "$W/s.json" -o "$W/plain.h5" -q || { bad "plain sweep"; exit 1; }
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
  if [ $rc -eq 0 ] && [ $same -eq 1 ]; then ok "mpirun -np $np: identical job files and summary"
  else bad "mpirun -np $np: rc $rc same $same: $(tail -3 "$W/log$np")"; fi
done
exit $fail
