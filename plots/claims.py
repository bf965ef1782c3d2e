#!/usr/bin/python3
"""The figures of the re-judged claims 1b, 2, 3, 5 and 6 (REPRODUCTION.md), each
with the definition it measures in its caption.

    /usr/bin/python3 plots/claims.py RUN_DIR OUT_DIR [claim1b|claim2|claim3|claim5|claim6 ...]

RUN_DIR holds the sweeps of sweeps/paper/ run under their own names:
unjam_body_softwalls.csv and unjam_size.csv (claim 1b, the seed spread of F_d^u
against N), body_flow_near.{h5,csv} (claim 2), body_spectrum_welch.h5
(claim 3), body_autocorrelation.h5 (claim 5), body_contacts.csv and
body_t1.csv (claim 6). Writes OUT_DIR/fig_claim*.png. A figure whose data is missing
stops the script with a message naming the file: none is drawn from
absent data.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from figures import attr, by, jobs, save, val  # noqa: E402

ALPHA, FD = "forces.attraction.alpha", "forces.drive.F_d"


def rows(path, *cols):
    if not os.path.exists(path):
        sys.exit(f"claims: {path} does not exist (run its sweep first)")
    out = [r for r in csv.DictReader(open(path)) if r["status"] == "complete"]
    for c in cols:
        if not out or any(r.get(c, "") == "" for r in out):
            sys.exit(f"claims: {path}: column {c} is missing or empty in a complete job")
    return out


def publish(fig, out, name, bottom, text):
    """Writes the figure with its caption (the definitions) below the axes."""
    fig.subplots_adjust(bottom=bottom)
    fig.text(0.01, 0.005, text, fontsize=6, va="bottom", ha="left", wrap=True)
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    print("wrote", os.path.join(out, name))


def mean_by(rs, keys, col):
    groups = {}
    for r in rs:
        groups.setdefault(tuple(float(r[k]) for k in keys), []).append(float(r[col]))
    return {k: (float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0, len(v)) for k, v in sorted(groups.items())}


def spread_table(run):
    """(N, alpha) -> (mean F_d^u, std/mean, seeds) from unjam_body_softwalls.csv (N =
    1000, the paper's scene) and unjam_size.csv (larger N)."""
    out = {}
    for name in ("unjam_body_softwalls.csv", "unjam_size.csv"):
        for r in rows(os.path.join(run, name), "F_u"):
            N = float(r.get("geometry.N") or 1000)
            out.setdefault((N, float(r[ALPHA])), []).append(float(r["F_u"]))
    return {k: (float(np.mean(v)), float(np.std(v, ddof=1) / np.mean(v)), len(v)) for k, v in sorted(out.items()) if len(v) > 1}


def claim1b(run, out):
    t = spread_table(run)
    alphas = sorted({k[1] for k in t if len({n for n, a in t if a == k[1]}) >= 2})
    if not alphas:
        sys.exit("claims: unjam_body_softwalls.csv and unjam_size.csv give no alpha at two sizes")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(8.4, 3.9))
    lines = []
    for c, a in zip(plt.cm.viridis(np.linspace(0, 0.9, len(alphas))), alphas):
        N = np.array([n for n, al in t if al == a])
        m = np.array([t[(n, a)][0] for n in N])
        sp = np.array([t[(n, a)][1] for n in N])
        k = np.array([t[(n, a)][2] for n in N])
        # std/mean from k seeds scatters by ~1/sqrt(2 (k - 1)) of itself.
        ax.errorbar(N, np.maximum(sp, 1e-4), yerr=sp / np.sqrt(2 * (k - 1)), fmt="o", ms=4, color=c, capsize=2,
                    label=f"alpha = {a:g}")
        ok = sp > 0  # a spread of 0 (all seeds in one bisection bracket) has no logarithm
        if ok.sum() >= 2:
            beta, lnA = np.polyfit(np.log(N[ok]), np.log(sp[ok]), 1)
            NN = np.geomspace(N.min(), max(N.max(), 1e5), 50)
            ax.plot(NN, np.exp(lnA) * NN ** beta, "-", lw=0.8, color=c)
            n2 = float(np.exp((np.log(0.02) - lnA) / beta)) if beta < 0 else float("inf")
            lines.append(f"alpha = {a:g}: spread ~ N^{beta:.2f}, 2 % at N ~ {n2:.2g}")
        else:
            lines.append(f"alpha = {a:g}: fewer than two sizes with a non-zero spread, no fit")
        bx.errorbar(N, m, yerr=m * sp / np.sqrt(k), fmt="o-", ms=4, color=c, capsize=2, label=f"alpha = {a:g}")
    ax.axhline(0.02, color="k", lw=0.5, ls="--")
    ax.set_xscale("log"); ax.set_yscale("log")
    ax.set_xlabel("N (channel length and width ~ sqrt(N))"); ax.set_ylabel("std/mean of F_d^u over seeds")
    ax.legend(fontsize=7)
    bx.set_xscale("log")
    bx.set_xlabel("N"); bx.set_ylabel("mean F_d^u (+- s.e.)")
    bx.legend(fontsize=7)
    for l in lines:
        print(l)
    publish(fig, out, "fig_claim1b_seed_spread.png", 0.27,
            "Claim 1b. F_d^u by bisection (rel_tol 1 %, persistent jam criterion, body-force drive) for k = 3-5 seeds at "
            "each N on the paper's aspect 3 and phi = 0.95; left: its spread std/mean over the seeds (bars: the scatter "
            "of a k-seed estimate, 1/sqrt(2 (k - 1)) of it), a power law fitted per alpha, and the paper's 2 % "
            "(dashed); right: the mean. " + "; ".join(lines) + ". soft walls (walls.backstop off) at every size: sweeps/paper/unjam_body_softwalls.json (N = 1000), unjam_size.json.")


def claim2(run, out):
    rs = rows(os.path.join(run, "body_flow_near.csv"), "fluctuation", "noise_floor")
    fl = mean_by(rs, (ALPHA, FD), "fluctuation")
    nf = mean_by(rs, (ALPHA, FD), "noise_floor")
    alphas = sorted({k[0] for k in fl})
    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    for c, a in zip(plt.cm.viridis(np.linspace(0, 0.9, len(alphas))), alphas):
        F = [k[1] for k in fl if k[0] == a]
        ax.plot(F, [fl[(a, f)][0] for f in F], "o-", ms=3, color=c, label=f"alpha = {a:g}")
        ax.plot(F, [nf[(a, f)][0] for f in F], "--", lw=0.9, color=c)
    ax.set_yscale("log")
    ax.set_xlabel("F_d (body-force drive: applied = nominal)")
    ax.set_ylabel("velocity fluctuation std/mean")
    ax.legend(fontsize=7)
    publish(fig, out, "fig_claim2_fluctuation.png", 0.27,
            "Claim 2. Solid: std/mean over time of v_c(t), the mean v_x of the bubbles with |x' - 0.5| <= 0.05 and "
            "|y - Ly/2| <= 0.1 Ly sampled every 10 steps over 400 tau (analysis.centreline), mean of 2 seeds. "
            "Dashed: its sampling floor sqrt(<s^2/n>)/|mean|, s^2 the spread of the n bubbles' v_x in a sample: "
            "what a steady flow of independent bubbles shows. sweeps/paper/body_flow_near.json.")


def claim3(run, out):
    items = jobs(os.path.join(run, "body_spectrum_welch.h5"))
    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    fds = by([(a, g) for a, g in items if int(a.get("seed", 1)) == 1], FD)
    for c, (fd, js) in zip(plt.cm.plasma(np.linspace(0, 0.85, len(fds))), fds.items()):
        g = js[0][1]
        f = val(g, "analysis/spectrum/frequency")[1:]
        p = val(g, "analysis/spectrum/power")[1:]
        e = val(g, "analysis/spectrum/power_err")[1:]
        cen = float(attr(g["analysis/spectrum"], "centroid"))
        ax.loglog(f, p, "-", color=c, lw=1, label=f"F_d = {fd:g} (centroid {cen:.3f}/tau)")
        ax.fill_between(f, np.maximum(p - e, p * 1e-3), p + e, color=c, alpha=0.25, lw=0)
    ax.set_xlabel("frequency (1/tau)")
    ax.set_ylabel("PSD of the elastic energy")
    ax.legend(fontsize=6)
    publish(fig, out, "fig_claim3_welch.png", 0.27,
            "Claim 3. Welch estimate of the one-sided PSD of the elastic energy's fluctuation (analysis.spectrum, "
            "method welch): 50 tau segments, 50 % overlap, Hann window, each segment's mean removed, "
            "normalised so that sum P df = the mean square; band: +- the standard error of each bin over the "
            "segments; centroid = sum f P / sum P. alpha = 1, seed 1, body-force drive. "
            "sweeps/paper/body_spectrum_welch.json.")


def claim5(run, out):
    items = jobs(os.path.join(run, "body_autocorrelation.h5"))
    sel = [(a, g) for a, g in items if a.get("analysis.autocorrelation.fluctuation") == "per_bubble" and int(a.get("seed", 1)) == 1]
    if not sel:
        sys.exit("claims: body_autocorrelation.h5 has no complete per_bubble job of seed 1")
    fds = by(sel, FD)
    fig, axs = plt.subplots(1, len(fds), figsize=(4.2 * len(fds), 4.0), squeeze=False)
    for ax, (fd, js) in zip(axs[0], fds.items()):
        al = by(js, ALPHA)
        for c, (a, gs) in zip(plt.cm.viridis(np.linspace(0, 0.9, len(al))), al.items()):
            g = gs[0][1]
            lag = val(g, "analysis/autocorrelation/lag")
            ax.plot(lag, val(g, "analysis/autocorrelation/C_x"), "-", color=c, lw=1, label=f"alpha = {a:g}, C_x")
            ax.plot(lag, val(g, "analysis/autocorrelation/C_y"), ":", color=c, lw=1)
        ax.axhline(np.exp(-1), color="k", lw=0.5)
        ax.set_xlabel("lag (tau)")
        ax.set_ylabel("C(lag)")
        ax.set_title(f"F_d = {fd:g}", fontsize=9)
        ax.legend(fontsize=6)
    publish(fig, out, "fig_claim5_autocorrelation.png", 0.3,
            "Claim 5. Velocity autocorrelation, per_bubble form (analysis.autocorrelation): each bubble's own "
            "time mean removed (the foam's shared motion stays in), autocovariance by FFT summed over bubbles, "
            "normalised to 1 at lag 0; solid C_x, dotted C_y; the line at 1/e gives the decay time. Seed 1, "
            "body-force drive. sweeps/paper/body_autocorrelation.json.")


def claim6(run, out):
    rc = rows(os.path.join(run, "body_contacts.csv"), "contacts_broken")
    rt = rows(os.path.join(run, "body_t1.csv"), "neighbour_changes")
    ov = mean_by([r for r in rc if r["analysis.contact_changes.contact"] == "overlap"], (FD, ALPHA), "contacts_broken")
    bd = mean_by([r for r in rc if r["analysis.contact_changes.contact"] == "band"], (FD, ALPHA), "contacts_broken")
    t1 = mean_by(rt, (FD, ALPHA), "neighbour_changes")
    fds = sorted({k[0] for k in t1} | {k[0] for k in ov})
    fig, axs = plt.subplots(1, len(fds), figsize=(3.6 * len(fds), 3.9), squeeze=False)
    for ax, fd in zip(axs[0], fds):
        for data, lab, m in ((ov, "contacts broken (overlap)", "o-"), (bd, "contacts broken (band)", "s-"),
                             (t1, "T1s (power triangulation)", "^-")):
            A = [k[1] for k in data if k[0] == fd]
            if A:
                ax.errorbar(A, [data[(fd, a)][0] for a in A], yerr=[data[(fd, a)][1] for a in A], fmt=m, ms=3,
                            capsize=2, label=lab)
        ax.set_xlabel("alpha")
        ax.set_ylabel("per time step")
        ax.set_title(f"F_d = {fd:g}", fontsize=9)
        ax.legend(fontsize=6)
    publish(fig, out, "fig_claim6_changes.png", 0.33,
            "Claim 6. Per time step, mean of 2 seeds (bars: their spread). Contacts broken (analysis.contact_changes, "
            "every step, hysteresis 0.01 <R>): overlap = delta > 0; band = delta >= -eps (the attraction band). "
            "T1s (analysis.neighbour_changes, every 10 steps): (lost + formed)/2 neighbour pairs of the radical "
            "(power) Delaunay triangulation between consecutive triangulations, per step. Body-force drive. "
            "sweeps/paper/body_contacts.json, body_t1.json.")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    run, out = sys.argv[1], sys.argv[2]
    which = sys.argv[3:] or ["claim1b", "claim2", "claim3", "claim5", "claim6"]
    table = {"claim1b": claim1b, "claim2": claim2, "claim3": claim3, "claim5": claim5, "claim6": claim6}
    for w in which:
        if w not in table:
            sys.exit(f"claims: got {w}; expected one of {', '.join(table)}")
    os.makedirs(out, exist_ok=True)
    for w in which:
        table[w](run, out)


if __name__ == "__main__":
    main()
