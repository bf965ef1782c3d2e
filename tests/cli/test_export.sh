#!/usr/bin/env bash
# foamjam export --format extxyz: Debian's python3-ase reads the file back
# with the run's positions, radii, velocities, box and pbc, frame by frame;
# bad input exits 2 and writes nothing.
set -u
FJ=$(readlink -f "$1"); T=$(readlink -f "$2")
. "$(dirname "$0")/lib.sh"
cd "$W"
"$FJ" run "$T/scenes/small.json" -o r.h5 -q --steps 1200 || bad "run"
out=$("$FJ" export r.h5 2>&1); rc=$?
[ $rc -eq 0 ] && [ -s r.xyz ] && ok "export: $out" || bad "export: exit $rc: $out"
/usr/bin/python3 - <<'PY' && ok "ASE reads the extended XYZ back exactly" || bad "ASE read-back"
import sys
import ase.io, h5py, numpy as np
frames = ase.io.read("r.xyz", index=":")
with h5py.File("r.h5") as f:
    pos = f["particles/bubbles/position/value"][:]
    vel = f["particles/bubbles/velocity/value"][:]
    rad = f["particles/bubbles/radius"][:]
    fixed = f["particles/bubbles/fixed"][:]
    edges = f["particles/bubbles/box/edges"][:]
ok = len(frames) == pos.shape[0]
for a, p, v in zip(frames, pos, vel):
    ok &= np.array_equal(a.positions[:, :2], p) and np.all(a.positions[:, 2] == 0)
    ok &= np.array_equal(a.arrays["radius"], rad) and np.array_equal(a.arrays["velo"][:, :2], v)
    ok &= np.array_equal(a.arrays["fixed"], fixed.astype(int))
    # ASE's own velocity: momenta / masses, masses = the scene's mass (0.1).
    ok &= np.allclose(a.get_masses(), 0.1, rtol=0, atol=0)
    ok &= np.allclose(a.get_velocities()[:, :2], v, rtol=1e-15, atol=1e-300)
    ok &= list(a.pbc) == [True, False, False] and np.allclose(a.cell.lengths(), [edges[0], edges[1], 1.0], rtol=0, atol=0)
print("frames", len(frames), "bubbles", len(frames[0]), "ok" if ok else "MISMATCH")
sys.exit(0 if ok and len(frames) >= 2 else 1)
PY
out=$("$FJ" export r.h5 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'exists already' <<<"$out" && ok "export: existing output refused" || bad "export existing: $rc $out"
h5mkgrp -p foreign.h5 /x
out=$("$FJ" export foreign.h5 2>&1); rc=$?
[ $rc -eq 2 ] && [ ! -e foreign.xyz ] && ok "export: foreign file refused ($out)" || bad "export foreign: $rc $out"
out=$("$FJ" export r.h5 --format pdb -o x.pdb 2>&1); rc=$?
[ $rc -eq 2 ] && [ ! -e x.pdb ] && grep -q -- '--format' <<<"$out" && ok "export: unknown format refused" || bad "export format: $rc $out"
# A sweep file's job: --job N (or its name); without --job, one clear line.
printf '%s' '{"base": "'"$T"'/scenes/small.json", "axes": {"forces.drive.F_d": [0.1, 0.2]}}' > sw.json
"$FJ" sweep sw.json -o sw.h5 -q 2>/dev/null || bad "sweep for export"
out=$("$FJ" export sw.h5 --job 1 -o j1.xyz 2>&1); rc=$?
n1=$(head -1 j1.xyz 2>/dev/null)
out2=$("$FJ" export sw.h5.jobs/job_00001.h5 -o j1b.xyz 2>&1)
[ $rc -eq 0 ] && [ -n "$n1" ] && cmp -s j1.xyz j1b.xyz && ok "export --job 1 of a sweep equals the job's own file" || bad "export --job: $rc $out"
out=$("$FJ" export sw.h5 -o j.xyz 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- '--job' <<<"$out" && [ ! -e j.xyz ] && ok "export of a sweep without --job: exit 2 ($out)" || bad "export sweep no job: $rc $out"
out=$("$FJ" export sw.h5 --job 7 -o j.xyz 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q 'no such job' <<<"$out" && ok "export --job of a missing job: exit 2" || bad "export missing job: $rc $out"
exit $fail
