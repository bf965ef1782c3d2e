#!/usr/bin/python3
"""The jamming point of a compress sweep (docs/jamming.md).

Usage: plots/jamming.py SWEEP.h5 OUT.png

Reads every job's /analysis/compression (protocol bisect) and its scene,
and draws, per size N: (a) the pressure against phi - phi_c of each
packing above its own phi_c, (b) Z - 4 of the non-rattlers against
phi - phi_c, (c) the distribution of phi_c (one tick per packing, the mean
and sd). The lines show slopes 1 and 1/2, the harmonic discs' expected
beta and gamma.
"""
import json
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def text(v):
    """An HDF5 string as str (h5py gives bytes for fixed-length strings)."""
    return v.decode() if isinstance(v, bytes) else str(v)


def packings(path):
    out = []
    with h5py.File(path, "r") as f:
        for name in sorted(f["jobs"]):
            job = f["jobs"][name]
            if "analysis/compression" not in job:
                continue
            g = job["analysis/compression"]
            if text(g.attrs.get("protocol")) != "bisect" or g.attrs.get("bracketed") != 1:
                continue
            scene = json.loads(text(job["parameters/scene"][()]))
            above = g["stage"][:] == 4
            out.append({
                "N": scene["geometry"]["N"],
                "phi_c": float(g.attrs["phi_c"]),
                "d": g["phi"][:][above] - float(g.attrs["phi_c"]),
                "p": g["pressure"][:][above],
                "z": g["Z_nonrattler"][:][above],
                "thr": float(g.attrs["p_threshold"]),
            })
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    pk = packings(sys.argv[1])
    if not pk:
        sys.exit(f"{sys.argv[1]}: no compress job with protocol bisect")
    sizes = sorted({k["N"] for k in pk})
    colours = dict(zip(sizes, plt.cm.viridis(np.linspace(0, 0.85, len(sizes)))))
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for k in pk:
        c = colours[k["N"]]
        ok = k["p"] > k["thr"]
        ax[0].loglog(k["d"][ok], k["p"][ok], "-", color=c, lw=0.6, alpha=0.6)
        zk = k["z"] - 4
        ax[1].loglog(k["d"][zk > 0], zk[zk > 0], "-", color=c, lw=0.6, alpha=0.6)
    d = np.logspace(-6, -1, 10)
    ax[0].loglog(d, 0.25 * d, "k--", lw=1, label="slope 1")
    ax[1].loglog(d, 3.5 * d ** 0.5, "k--", lw=1, label="slope 1/2")
    for a, lab in ((ax[0], "pressure p [F0/<R>]"), (ax[1], "Z - 4 (non-rattlers)")):
        a.set_xlabel("phi - phi_c")
        a.set_ylabel(lab)
        a.legend(loc="upper left")
    for i, n in enumerate(sizes):
        v = np.array([k["phi_c"] for k in pk if k["N"] == n])
        ax[2].plot(v, np.full(v.size, i), "|", color=colours[n], ms=14)
        ax[2].errorbar(v.mean(), i + 0.25, xerr=v.std(ddof=1) if v.size > 1 else 0, fmt="o", color=colours[n], capsize=3)
    ax[2].set_yticks(range(len(sizes)), [f"N = {n}\n({sum(k['N'] == n for k in pk)} packings)" for n in sizes])
    ax[2].set_xlabel("phi_c (tick: one packing; dot and bar: mean and sd)")
    for n in sizes:
        ax[0].plot([], [], color=colours[n], label=f"N = {n}")
    ax[0].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
