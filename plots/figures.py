#!/usr/bin/python3
"""Every figure of the paper from foamjam sweep files.

    /usr/bin/python3 plots/figures.py RUN_DIR OUT_DIR

RUN_DIR holds the merged sweep files flow.h5, energy.h5, unjam.h5 and
ramp.h5 (from sweeps/paper/*.json, or the reduced sweeps/quick_figures/),
and optionally flow_near.h5 (drives close to F_d^u, merged with flow.h5),
ramp_fine.h5, ramp_long.h5 and energy_scaled.h5 (extra figures with
suffixes _fine, _long and _scaled).
Each figure reads only what it needs and stops with a message naming the
file and dataset when something is missing: a figure is never drawn from
absent data. Writes OUT_DIR/fig_*.png and OUT_DIR/figures.json (the numbers
behind the figures, for REPRODUCTION.md).
"""
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ALPHA, FD, SEED = "forces.attraction.alpha", "forces.drive.F_d", "seed"
DPI = 90


class Missing(SystemExit):
    pass


def need(g, name, what=""):
    if name not in g:
        raise Missing(f"figures: {g.file.filename}: {g.name}/{name} is missing{' (' + what + ')' if what else ''}")
    return g[name]


def attr(g, name):
    if name not in g.attrs:
        raise Missing(f"figures: {g.file.filename}: attribute {name} of {g.name} is missing")
    v = g.attrs[name]
    return v.decode() if isinstance(v, bytes) else v


def jobs(path, complete_only=True):
    if not os.path.exists(path):
        raise Missing(f"figures: {path} does not exist (run the sweep first)")
    f = h5py.File(path, "r")
    js = need(f, "jobs", "not a foamjam sweep file")
    out = []
    for name in sorted(js):
        g = js[name]
        st = attr(g, "foamjam_status")
        if complete_only and st != "complete":
            continue
        axes = json.loads(attr(g, "axes"))
        out.append((axes, g))
    if not out:
        raise Missing(f"figures: {path} holds no complete job")
    return out


# What every complete job of each sweep must hold; checked before drawing,
# so no figure quietly skips a job that lacks a dataset.
REQUIRED = {
    "flow.h5": ["analysis/velocity_profile/y", "analysis/velocity_profile/vx_scaled", "analysis/centreline/x_prime",
                "analysis/centreline/mean", "analysis/centreline/fluctuation", "analysis/flux/mean",
                "analysis/contact_changes/broken", "analysis/contact_changes/time",
                "analysis/contact_changes/histogram_value", "analysis/contact_changes/histogram_count",
                "parameters/scene"],
    "energy.h5": ["observables/elastic_energy/time", "observables/elastic_energy/value",
                  "observables/kinetic_energy/value", "observables/attractive_energy/value",
                  "analysis/spectrum/frequency", "analysis/spectrum/power", "analysis/autocorrelation/lag",
                  "analysis/autocorrelation/C", "analysis/contact_network/segment",
                  "analysis/contact_network/relative_delta", "particles/bubbles/box/edges", "parameters/scene"],
    "unjam.h5": ["analysis/unjamming"],
    "ramp.h5": ["analysis/ramp"],
}


def require(path, items):
    for _, g in items:
        for d in REQUIRED[os.path.basename(path)]:
            need(g, d)
    return items


def val(g, path):
    return np.asarray(need(g, path)[()])


def by(items, key):
    groups = {}
    for axes, g in items:
        groups.setdefault(axes.get(key), []).append((axes, g))
    return dict(sorted(groups.items(), key=lambda kv: (kv[0] is None, kv[0])))


def save(fig, out, name):
    path = os.path.join(out, name)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print("wrote", path)


def flow_figures(run, out, summary, fu_by_alpha):
    items = require("flow.h5", jobs(os.path.join(run, "flow.h5")))
    near = os.path.join(run, "flow_near.h5")  # optional: drives close to F_d^u (sweeps/paper/flow_near.json)
    if os.path.exists(near):
        REQUIRED["flow_near.h5"] = REQUIRED["flow.h5"]
        items = items + require("flow_near.h5", jobs(near))
    alphas = by(items, ALPHA)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(alphas)))
    # 1. Velocity profiles scaled by the centreline value, with Poiseuille.
    a1 = max(alphas)
    fig, ax = plt.subplots(figsize=(4.6, 3.6))
    fds = by(alphas[a1], FD)
    prof = {fd: js for fd, js in fds.items() if fd >= 0.1 and abs(fd * 10 - round(fd * 10)) < 1e-9 and round(fd * 10) % 2 == 1}
    if len(prof) < 2:
        prof = fds
    cm = plt.cm.plasma(np.linspace(0, 0.85, len(prof)))
    for c, (fd, js) in zip(cm, prof.items()):
        y = val(js[0][1], "analysis/velocity_profile/y")
        v = np.mean([val(g, "analysis/velocity_profile/vx_scaled") for _, g in js], axis=0)
        # Bins beside the walls hold few bubble centres (a bubble's centre
        # sits at least its radius from the wall row): a handful of samples
        # there is noise, so bins with < 20 % of the median bin's samples
        # are masked.
        if all("analysis/velocity_profile/count" in g for _, g in js):
            n = np.sum([val(g, "analysis/velocity_profile/count") for _, g in js], axis=0)
            v = np.where(n >= 0.2 * np.median(n), v, np.nan)
        ax.plot(y / y.max() if y.max() > 0 else y, v, "-", color=c, label=f"F_d = {fd:g}")
    yy = np.linspace(0, 1, 101)
    ax.plot(yy, 4 * yy * (1 - yy), "k--", label="Poiseuille")
    ax.set_xlabel("y / L_y (bin centres)")
    ax.set_ylabel("v_x(y) / v_c")
    ax.set_title(f"velocity profiles, alpha = {a1:g} (sparse wall bins masked)", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    save(fig, out, "fig_profiles.png")
    # 2. Centreline velocity at three x' vs F_d (alpha = a1), and the flux.
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(8, 3.4))
    xp = val(fds[next(iter(fds))][0][1], "analysis/centreline/x_prime")
    F = sorted(fds)
    vc = np.array([np.mean([val(g, "analysis/centreline/mean") for _, g in fds[fd]], axis=0) for fd in F])
    q = np.array([np.mean([val(g, "analysis/flux/mean") for _, g in fds[fd]], axis=0) for fd in F])
    for k in range(len(xp)):
        ax.plot(F, vc[:, k], "o-", ms=3, label=f"x' = {xp[k]:g}")
        bx.plot(F, q[:, k], "o-", ms=3, label=f"x' = {xp[k]:g}")
    ax.set_xlabel("F_d"); ax.set_ylabel("centreline v_x"); ax.legend(fontsize=7); ax.set_title(f"alpha = {a1:g}")
    bx.set_xlabel("F_d"); bx.set_ylabel("area flux per section"); bx.legend(fontsize=7)
    save(fig, out, "fig_centreline_xprime.png")
    summary["centreline_xprime"] = {"alpha": a1, "F_d": F, "x_prime": xp.tolist(), "v_c": vc.tolist(), "flux": q.tolist()}
    # 3-5. Centreline (middle x') and fluctuation vs F_d for each alpha; collapse.
    fig, ax = plt.subplots(figsize=(4.6, 3.6))
    fig2, ax2 = plt.subplots(figsize=(4.6, 3.6))
    fig3, ax3 = plt.subplots(figsize=(4.6, 3.6))
    fig4, ax4 = plt.subplots(figsize=(4.6, 3.6))
    mid = len(xp) // 2
    summary["per_alpha"] = {}
    for c, (a, js) in zip(colors, alphas.items()):
        fa = by(js, FD)
        F = np.array(sorted(fa))
        v = np.array([np.mean([val(g, "analysis/centreline/mean")[mid] for _, g in fa[fd]]) for fd in F])
        fl = np.array([np.nanmean([val(g, "analysis/centreline/fluctuation")[mid] for _, g in fa[fd]]) for fd in F])
        # contact changes (broken contacts) per time step, over the measured window
        br = []
        for fd in F:
            per = []
            for _, g in fa[fd]:
                b = val(g, "analysis/contact_changes/broken")
                t = val(g, "analysis/contact_changes/time")
                dt = json.loads(need(g, "parameters/scene")[()].decode())["dynamics"]["dt"]
                span = (t[-1] - t[0]) / dt if len(t) > 1 else np.nan
                per.append(b[1:].sum() / span if span and span > 0 else np.nan)
            br.append(np.nanmean(per))
        ax.plot(F, v, "o-", ms=3, color=c, label=f"alpha = {a:g}")
        ax2.plot(F, fl, "o-", ms=3, color=c, label=f"alpha = {a:g}")
        ax4.plot(F, br, "o-", ms=3, color=c, label=f"alpha = {a:g}")
        if a in fu_by_alpha:
            ax3.plot(F / fu_by_alpha[a][0], v, "o-", ms=3, color=c, label=f"alpha = {a:g}")
        summary["per_alpha"][str(a)] = {"F_d": F.tolist(), "v_c": v.tolist(), "fluctuation": fl.tolist(),
                                         "broken_per_step": list(map(float, br))}
    ax.set_xlabel("F_d"); ax.set_ylabel("centreline v_x (x' = %g)" % xp[mid]); ax.legend(fontsize=7)
    ax2.set_xlabel("F_d"); ax2.set_ylabel("std / mean of centreline v_x"); ax2.set_yscale("log"); ax2.legend(fontsize=7)
    ax4.set_xlabel("F_d"); ax4.set_ylabel("broken contacts per time step"); ax4.legend(fontsize=7)
    ax3.set_xlabel("F_d / F_d^u"); ax3.set_ylabel("centreline v_x"); ax3.legend(fontsize=7, loc="upper left")
    if fu_by_alpha:
        ins = ax3.inset_axes([0.6, 0.12, 0.36, 0.36])
        A = np.array(sorted(fu_by_alpha))
        U = np.array([fu_by_alpha[a][0] for a in A]); S = np.array([fu_by_alpha[a][1] for a in A])
        ins.errorbar(A, U, yerr=S, fmt="o", ms=3)
        if len(A) >= 2:
            p = np.polyfit(A, U, 1)
            ins.plot(A, np.polyval(p, A), "k-", lw=0.8)
            summary["fit"] = {"slope": float(p[0]), "intercept": float(p[1])}
        ins.set_xlabel("alpha", fontsize=6); ins.set_ylabel("F_d^u", fontsize=6); ins.tick_params(labelsize=6)
    save(fig, out, "fig_centreline_alpha.png")
    save(fig2, out, "fig_fluctuations.png")
    save(fig3, out, "fig_collapse.png")
    save(fig4, out, "fig_contact_changes.png")
    # Distribution of contact changes per sample at the largest alpha.
    fig, ax = plt.subplots(figsize=(4.6, 3.6))
    fa = by(alphas[a1], FD)
    for c, fd in zip(plt.cm.plasma(np.linspace(0, 0.85, len(fa))), sorted(fa)):
        g = fa[fd][0][1]
        hv = val(g, "analysis/contact_changes/histogram_value")
        hc = val(g, "analysis/contact_changes/histogram_count")
        if hc.sum() > 0:
            ax.plot(hv, hc / hc.sum(), "o-", ms=2, color=c, label=f"F_d = {fd:g}")
    ax.set_yscale("log"); ax.set_xlabel("broken contacts per sample"); ax.set_ylabel("probability")
    ax.set_title(f"alpha = {a1:g}"); ax.legend(fontsize=6, ncol=2)
    save(fig, out, "fig_contact_change_distribution.png")


def unjam_data(run, summary):
    items = require("unjam.h5", jobs(os.path.join(run, "unjam.h5")))
    fu = {}
    for a, js in by(items, ALPHA).items():
        vals = [float(attr(need(g, "analysis/unjamming"), "F_u")) for _, g in js]
        fu[a] = (float(np.mean(vals)), float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0, vals)
    summary["F_u"] = {str(a): {"mean": m, "std": s, "values": v} for a, (m, s, v) in fu.items()}
    return fu


def ramp_figure(run, out, summary, fu, fname="ramp.h5", suffix=""):
    items = require("ramp.h5", jobs(os.path.join(run, fname)))
    fig, ax = plt.subplots(figsize=(4.6, 3.6))
    rows = {}
    for a, js in by(items, ALPHA).items():
        fr = [float(attr(need(g, "analysis/ramp"), "F_ramp")) for _, g in js]
        fr = [x for x in fr if x > 0]
        if fr:
            rows[a] = (float(np.mean(fr)), fr)
    A = sorted(rows)
    ax.plot(A, [rows[a][0] for a in A], "s-", label="ramped (history)")
    B = sorted(fu)
    ax.errorbar(B, [fu[a][0] for a in B], yerr=[fu[a][1] for a in B], fmt="o-", label="F_d^u (fresh state)")
    ax.set_xlabel("alpha"); ax.set_ylabel("unjamming force"); ax.legend(fontsize=7)
    ax.set_title(f"ramp: {fname}", fontsize=8)
    save(fig, out, f"fig_ramp{suffix}.png")
    summary["F_ramp" + suffix] = {str(a): {"mean": m, "values": v} for a, (m, v) in rows.items()}


def energy_figures(run, out, summary, fname="energy.h5", suffix=""):
    items = require("energy.h5", jobs(os.path.join(run, fname)))
    # Energy series (alpha = 1 runs at the two drives with no alpha override).
    pair = [(axes, g) for axes, g in items if ALPHA not in axes]
    pair.sort(key=lambda t: t[0][FD])
    if len(pair) < 2:
        raise Missing(f"figures: {fname} needs two jobs without an alpha override (alpha = 1 at two drives)")
    fig, axs = plt.subplots(len(pair), 1, figsize=(6.5, 2.6 * len(pair)))
    fig2, axs2 = plt.subplots(1, len(pair), figsize=(8, 3.2))
    summary["energy" + suffix] = {}
    for ax, bx, (axes, g) in zip(axs, axs2, pair):
        t = val(g, "observables/elastic_energy/time")
        el = val(g, "observables/elastic_energy/value")
        ke = val(g, "observables/kinetic_energy/value")
        at = val(g, "observables/attractive_energy/value")
        transient = json.loads(need(g, "parameters/scene")[()].decode())["run"]["transient"]
        meas = t >= t[0] + transient
        ax.plot(t, el, lw=0.6, label="elastic")
        ax.plot(t, ke, lw=0.6, label="kinetic")
        ax.set_xlabel("t [tau]"); ax.set_ylabel("energy"); ax.set_title(f"F_d = {axes[FD]:g}", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        fq = val(g, "analysis/spectrum/frequency")
        ps = val(g, "analysis/spectrum/power")
        ins = ax.inset_axes([0.08, 0.55, 0.3, 0.38])
        ins.loglog(fq[1:], ps[1:], lw=0.6)
        ins.set_xlabel("f", fontsize=6); ins.set_ylabel("P(f)", fontsize=6); ins.tick_params(labelsize=5)
        bx.plot(ke, at, ".", ms=1)
        bx.set_xlabel("kinetic energy"); bx.set_ylabel("attractive energy"); bx.set_title(f"F_d = {axes[FD]:g}", fontsize=9)
        w = ps[1:] / ps[1:].sum()
        summary["energy" + suffix][str(axes[FD])] = {
            # Means over the measured window (the series starts with the transient),
            # as plots/reproduction.py takes them for REPRODUCTION.md.
            "mean_elastic": float(el[meas].mean()), "mean_kinetic": float(ke[meas].mean()), "mean_attractive": float(at[meas].mean()),
            "spectral_centroid": float((fq[1:] * w).sum()), "peak_frequency": float(fq[1:][np.argmax(ps[1:])])}
    save(fig, out, f"fig_energy_series{suffix}.png")
    save(fig2, out, f"fig_attractive_vs_kinetic{suffix}.png")
    # Autocorrelations at F_d = 0.8 for each alpha.
    ac = [(axes, g) for axes, g in items if ALPHA in axes]
    fig, ax = plt.subplots(figsize=(4.6, 3.6))
    summary["autocorrelation" + suffix] = {}
    for c, (axes, g) in zip(plt.cm.viridis(np.linspace(0, 0.9, len(ac))), sorted(ac, key=lambda t: t[0][ALPHA])):
        lag = val(g, "analysis/autocorrelation/lag")
        C = val(g, "analysis/autocorrelation/C")
        ax.plot(lag, C, color=c, label=f"alpha = {axes[ALPHA]:g}")
        te = attr(need(g, "analysis/autocorrelation"), "decay_time") if "decay_time" in g["analysis/autocorrelation"].attrs else float("nan")
        summary["autocorrelation" + suffix][str(axes[ALPHA])] = {"decay_time": float(te)}
    ax.set_xlabel("lag [tau]"); ax.set_ylabel("C(lag)"); ax.set_xlim(0, None); ax.legend(fontsize=7)
    ax.set_title(f"velocity autocorrelation, F_d = {ac[0][0][FD]:g}")
    save(fig, out, f"fig_autocorrelation{suffix}.png")
    # Contact-network snapshot of the stick-slip run.
    g = pair[0][1]
    seg = val(g, "analysis/contact_network/segment")
    rel = val(g, "analysis/contact_network/relative_delta")
    edges = val(g, "particles/bubbles/box/edges")
    fig, ax = plt.subplots(figsize=(8, 8 * edges[1] / edges[0] + 0.6))
    from matplotlib.collections import LineCollection
    lc = LineCollection(seg.reshape(-1, 2, 2), linewidths=0.3 + 6 * rel, colors="k")
    ax.add_collection(lc)
    ax.set_xlim(0, edges[0]); ax.set_ylim(0, edges[1]); ax.set_aspect("equal")
    ax.set_title(f"contact network (delta > 5 % of R_i + R_j), F_d = {pair[0][0][FD]:g}, alpha = 1", fontsize=9)
    save(fig, out, f"fig_contact_network{suffix}.png")


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: figures.py RUN_DIR OUT_DIR")
    run, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    summary = {"run_dir": run}
    fu = unjam_data(run, summary)
    flow_figures(run, out, summary, fu)
    ramp_figure(run, out, summary, fu)
    energy_figures(run, out, summary)
    # Optional extra sweeps of sweeps/paper/: a finer ramp, and the energy
    # measurements at drives scaled by foamjam's own F_d^u.
    if os.path.exists(os.path.join(run, "ramp_fine.h5")):
        ramp_figure(run, out, summary, fu, "ramp_fine.h5", "_fine")
    if os.path.exists(os.path.join(run, "ramp_long.h5")):
        ramp_figure(run, out, summary, fu, "ramp_long.h5", "_long")
    if os.path.exists(os.path.join(run, "energy_scaled.h5")):
        energy_figures(run, out, summary, "energy_scaled.h5", "_scaled")
    with open(os.path.join(out, "figures.json"), "w") as f:
        json.dump(summary, f, indent=1, default=float)
    print("wrote", os.path.join(out, "figures.json"))


if __name__ == "__main__":
    main()
