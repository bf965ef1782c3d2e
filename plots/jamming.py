#!/usr/bin/python3
"""The jamming point of a compress sweep (docs/jamming.md).

Usage: plots/jamming.py SWEEP.h5 OUT.png
       plots/jamming.py --modulus SWEEP.h5 [SWEEP.h5 ...] OUT.png

Reads every job's /analysis/compression (protocol bisect) and its scene,
and draws, per size N: (a) the pressure against phi - phi_c of each
packing above its own phi_c, (b) Z - 4 of the non-rattlers against
phi - phi_c, (c) the distribution of phi_c (one tick per packing, the mean
and sd). The lines show slopes 1 and 1/2, the harmonic discs' expected
beta and gamma.

With --modulus: the shear modulus G (compress with shear_strain) against
phi - phi_c, per sweep file and family (radii, alpha = 0 only), the mean
over its packings at each step above phi_c with the standard error, the
shear ("pure" or "simple") from each file's compress parameters; the
line shows slope 1/2.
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
                "G": g["G"][:][above] if "G" in g else None,
                "radii": scene["geometry"].get("radii", "triangular"),
                "alpha": (scene.get("forces", {}).get("attraction") or {}).get("alpha", 0),
                "shear": json.loads(text(g.attrs.get("parameters", "{}"))).get("shear", "pure"),
            })
    return out


def modulus(srcs, dst):
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    drawn = 0
    for fi, src in enumerate(srcs):
        pk = [k for k in packings(src) if k["G"] is not None and k["alpha"] == 0]
        for radii in sorted({k["radii"] for k in pk}):
            sel = [k for k in pk if k["radii"] == radii and len(k["G"]) == len(pk[0]["G"])]
            if not sel:
                continue
            G = np.array([k["G"] for k in sel])
            d = np.median(np.array([k["d"] for k in sel]), axis=0)
            m, e = G.mean(axis=0), G.std(axis=0, ddof=1) / np.sqrt(len(sel))
            ok = m > 0
            ax.errorbar(d[ok], m[ok], yerr=e[ok], fmt="os"[fi % 2] + ("-" if fi == 0 else "--"), ms=3.5, lw=0.8,
                        capsize=2, mfc="none" if fi else None,
                        label=f"{radii}, {sel[0]['shear']} shear ({len(sel)} packings)")
            print(f"{src}: {radii}, {sel[0]['shear']} shear: G at phi - phi_c = {d[-1]:.3g}: {m[-1]:.4g} +- {e[-1]:.2g}")
            drawn += 1
    if not drawn:
        sys.exit(f"jamming.py: {', '.join(srcs)} hold no bisect job with G (compress shear_strain > 0)")
    x = np.logspace(-5, -1, 10)
    ax.loglog(x, 0.2 * x ** 0.5, "k:", lw=1, label="slope 1/2")
    ax.set_xlabel("phi - phi_c")
    ax.set_ylabel("G [F0/<R>] (mean over packings, standard error)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


def main():
    if len(sys.argv) >= 4 and sys.argv[1] == "--modulus":
        return modulus(sys.argv[2:-1], sys.argv[-1])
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
