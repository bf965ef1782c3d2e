#!/usr/bin/python3
"""Pareto plot of the accuracy/cost study: RMS trajectory error at t = 1 tau
against wall time per simulated tau, one line per integrator over the dt
ladder, for the paper's hard attraction cutoff and for the smooth one.

    /usr/bin/python3 plots/accuracy_pareto.py [bench/results/accuracy.csv] [docs/figures/accuracy_pareto.png]
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

src = sys.argv[1] if len(sys.argv) > 1 else "bench/results/accuracy.csv"
dst = sys.argv[2] if len(sys.argv) > 2 else "docs/figures/accuracy_pareto.png"
with open(src) as f:
    rows = [r for r in csv.DictReader(f)]
need = {"study", "integrator", "variant", "dt", "status", "wall_s_per_tau", "traj_rms_t1"}
missing = need - set(rows[0].keys() if rows else [])
if not rows or missing:
    sys.exit(f"accuracy_pareto: {src} has no rows or lacks columns {sorted(missing)}")
fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
marks = {"crank_nicolson_pc": "o-", "euler": "s-", "implicit_euler": "^-"}
for ax, variant, title in ((axes[0], "", "hard cutoff (paper)"), (axes[1], "smooth", "smooth cutoff")):
    for integ, mk in marks.items():
        pts = [(float(r["wall_s_per_tau"]), float(r["traj_rms_t1"]), float(r["dt"])) for r in rows
               if r["study"] == "dt" and r["integrator"] == integ and r["variant"] == variant and r["status"] == "ok"]
        if not pts:
            continue
        pts.sort()
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], mk, label=integ, ms=5)
        for w, e, dt in pts:
            ax.annotate(f"{dt:g}", (w, e), textcoords="offset points", xytext=(4, 3), fontsize=6)
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("wall time per simulated tau [s] (one core)")
    ax.grid(True, which="both", alpha=0.3)
axes[0].set_ylabel("RMS position error at t = 1 tau [<R>]")
axes[0].legend(fontsize=8)
fig.suptitle("accuracy vs cost, labels = dt (bench/accuracy)", fontsize=10)
fig.tight_layout()
fig.savefig(dst, dpi=110)
print(f"wrote {dst}")
