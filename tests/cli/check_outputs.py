#!/usr/bin/python3
"""Checks of what foamjam prints and writes, for tests/cli/test_outputs.sh.

    check_outputs.py table TABLE.txt SWEEP.csv
        every cell of the printed summary table against the CSV: the
        columns printed are the CSV's with a value in some row (the error
        column aside), every printed number reads back to the CSV's value
        within %.6g's rounding (5e-6 relative), an integer and a text cell
        as written, an empty cell as "-".
    check_outputs.py box RUN.h5 BOUNDARY_Y WALLS_WORD [WALL_SPEED]
        /particles/bubbles/box: boundary [periodic, BOUNDARY_Y], the walls
        text contains WALLS_WORD, wall_speed (when given) as stated.
    check_outputs.py pbc RUN.xyz T|F
        every frame of an extended XYZ file read by ASE has pbc (T, y, F).
    check_outputs.py units RUN.h5
        a unit attribute on every observable's value and time, on the
        particles' position, velocity, force, radius, fixed and box edges,
        and on every analysis dataset.
    check_outputs.py obstacle RUN.h5
        /obstacle's drag and lift are the time means of the observables
        obstacle_drag and obstacle_lift over the measured window (one
        normalisation: F0), with unit "F0"; drag_share = drag / the mean of
        drive_force.
"""
import csv
import sys

import numpy as np


def fail(msg):
    sys.exit("FAIL: " + msg)


def table(txt, csv_path):
    rows = list(csv.reader(open(csv_path)))
    head, data = rows[0], rows[1:]
    lines = [l.rstrip("\n") for l in open(txt) if l.startswith("  ")]
    # The table is the block of lines that starts with the header (its first
    # cell is "job"), one line per job.
    start = next((k for k, l in enumerate(lines) if l.split()[:1] == ["job"]), None)
    if start is None:
        fail(f"no table header in {txt}")
    tab = lines[start:start + 1 + len(data)]
    if len(tab) != 1 + len(data):
        fail(f"{len(tab) - 1} table rows for {len(data)} CSV rows")
    # Column k spans from where header cell k starts to where k + 1 starts.
    hl = tab[0]
    starts = [k for k in range(len(hl)) if hl[k] != " " and (k == 0 or hl[k - 1] == " ")]
    names = hl.split()
    if len(starts) != len(names):
        fail("header cells contain spaces: " + hl)
    expect = [c for k, c in enumerate(head) if c != "error" and any(r[k] for r in data)]
    if names != expect:
        fail(f"printed columns {names}, expected (CSV columns with a value) {expect}")
    cells = 0
    for r, line in zip(data, tab[1:]):
        for k, name in enumerate(names):
            lo = starts[k]
            hi = starts[k + 1] if k + 1 < len(starts) else len(line)
            got = line[lo:hi].strip()
            if k + 1 < len(starts) and line[hi - 1:hi] not in ("", " "):
                fail(f"cell {name} runs into the next column: {line!r}")
            want = r[head.index(name)]
            cells += 1
            if want == "":
                if got != "-":
                    fail(f"{name}: empty in the CSV, printed {got!r}")
                continue
            try:
                w = float(want)
            except ValueError:
                if got != want:
                    fail(f"{name}: CSV {want!r}, printed {got!r}")
                continue
            if want.lstrip("-").isdigit():
                if got != want:
                    fail(f"{name}: integer {want!r} printed {got!r}")
                continue
            g = float(got)
            if not (abs(g - w) <= 5e-6 * abs(w)):
                fail(f"{name}: CSV {want} printed {got} (relative error {abs(g - w) / abs(w) if w else abs(g):.2g})")
    print(f"ok: {cells} printed cells equal the CSV's ({len(names)} of {len(head)} columns)")


def box(path, by, word, speed=None):
    import h5py
    f = h5py.File(path, "r")
    b = f["particles/bubbles/box"]
    bound = [x.decode() if isinstance(x, bytes) else x for x in b.attrs["boundary"]]
    walls = b.attrs["walls"]
    walls = walls.decode() if isinstance(walls, bytes) else walls
    if bound != ["periodic", by]:
        fail(f"{path}: boundary {bound}, expected ['periodic', '{by}']")
    if word not in walls:
        fail(f"{path}: walls {walls!r} lacks {word!r}")
    if speed is not None:
        if "wall_speed" not in b.attrs or abs(b.attrs["wall_speed"] - float(speed)) > 1e-15:
            fail(f"{path}: wall_speed {b.attrs.get('wall_speed')} != {speed}")
    elif "wall_speed" in b.attrs:
        fail(f"{path}: wall_speed on fixed walls")
    print(f"ok: {path}: boundary {bound}, walls: {walls}")


def pbc(path, y):
    import ase.io
    frames = ase.io.read(path, index=":")
    want = [True, y == "T", False]
    for a in frames:
        if list(a.pbc) != want:
            fail(f"{path}: pbc {list(a.pbc)}, expected {want}")
    print(f"ok: {path}: {len(frames)} frames with pbc {want}")


def units(path):
    import h5py
    f = h5py.File(path, "r")
    missing = []
    need = [f"particles/bubbles/{n}/value" for n in ("position", "velocity", "force")]
    need += [f"particles/bubbles/{n}/time" for n in ("position", "velocity", "force")]
    need += ["particles/bubbles/radius", "particles/bubbles/fixed", "particles/bubbles/box/edges"]
    for n in f["observables"]:
        need += [f"observables/{n}/value", f"observables/{n}/time"]
    if "analysis" in f:
        f["analysis"].visititems(lambda name, o: need.append("analysis/" + name) if isinstance(o, h5py.Dataset) else None)
    for n in need:
        u = f[n].attrs.get("unit")
        if u is None or (u.decode() if isinstance(u, bytes) else u) == "":
            missing.append(n)
    if missing:
        fail(f"{path}: no unit on {missing}")
    t = f["observables/kinetic_energy/time"].attrs["unit"]
    if (t.decode() if isinstance(t, bytes) else t) != "tau":
        fail(f"{path}: time unit {t}")
    print(f"ok: {path}: {len(need)} datasets carry a unit")


def obstacle(path):
    import h5py
    import json
    f = h5py.File(path, "r")
    scene = json.loads(f["parameters/scene"][()])
    t = f["observables/obstacle_drag/time"][:]
    m = t > scene["run"]["transient"]
    g = f["obstacle"].attrs
    unit = g["unit"].decode() if isinstance(g["unit"], bytes) else g["unit"]
    if unit != "F0":
        fail(f"/obstacle unit {unit}")
    for obs, attr in (("obstacle_drag", "drag"), ("obstacle_lift", "lift")):
        x = f[f"observables/{obs}/value"][m]
        v = x.mean()
        u = f[f"observables/{obs}/value"].attrs["unit"]
        if (u.decode() if isinstance(u, bytes) else u) != "F0":
            fail(f"{obs} unit {u}")
        # Summation order differs (numpy pairs): 1e-12 of the mean |value|.
        if not abs(v - g[attr]) <= 1e-12 * np.abs(x).mean():
            fail(f"/obstacle {attr} = {g[attr]} but the observable's mean is {v}")
    share = g["drag"] / f["observables/drive_force/value"][m].mean()
    if not abs(share - g["drag_share"]) <= 1e-12 * abs(share):
        fail(f"drag_share {g['drag_share']} != drag / drive {share}")
    print(f"ok: /obstacle drag {g['drag']:.6g} F0 = the observable's mean; share of the drive {share:.4g}")


if __name__ == "__main__":
    what, args = sys.argv[1], sys.argv[2:]
    {"table": table, "box": box, "pbc": pbc, "units": units, "obstacle": obstacle}[what](*args)
