#!/usr/bin/python3
"""The quick sweep's jam diagram: centreline velocity (middle x') against the
drive for each alpha, one point per seed, jammed runs marked; the realised
drive on the x axis (the paper's inlet drive saturates, docs/model-choices.md).

    /usr/bin/python3 plots/quick_diagram.py [out/quick.csv] [out/quick.png]
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

src = sys.argv[1] if len(sys.argv) > 1 else "out/quick.csv"
dst = sys.argv[2] if len(sys.argv) > 2 else "out/quick.png"
rows = [r for r in csv.DictReader(open(src)) if r["status"] == "complete" and r["centreline_vx"]]
if not rows:
    sys.exit(f"quick_diagram.py: {src} has no complete run with a centreline velocity")
alphas = sorted({float(r["forces.attraction.alpha"]) for r in rows})
fig, ax = plt.subplots(figsize=(5, 3.6))
cmap = plt.get_cmap("viridis")
for k, a in enumerate(alphas):
    c = cmap(k / max(1, len(alphas) - 1))
    sel = [r for r in rows if float(r["forces.attraction.alpha"]) == a]
    by_F = {}  # nominal F_d -> [(realised, v)]: the line joins the seed means
    for r in sel:
        by_F.setdefault(float(r["F_d"]), []).append((float(r["F_d_realised"] or r["F_d"]), float(r["centreline_vx"])))
    F = sorted(by_F)
    mean = lambda f, k: sum(p[k] for p in by_F[f]) / len(by_F[f])  # noqa: E731
    ax.plot([mean(f, 0) for f in F], [mean(f, 1) for f in F], "-", color=c, label=f"alpha = {a:g}")
    for r in sel:
        x = float(r["F_d_realised"] or r["F_d"])
        jam = r["jammed"] == "1"
        ax.plot(x, float(r["centreline_vx"]), "x" if jam else "o", color=c, ms=6 if jam else 3,
                mfc="none" if not jam else c)
ax.plot([], [], "kx", label="jammed")
ax.set_xlabel("realised F_d (applied drive / (F0 Ly))")
ax.set_ylabel("centreline v_x (x' = 0.5)")
ax.set_xscale("log")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(dst, dpi=110)
print(f"jam diagram: {dst}")
