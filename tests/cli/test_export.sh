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
exit $fail
