#!/usr/bin/python3
"""Figures of the domains beyond the straight channel (docs/geometries.md).

    /usr/bin/python3 plots/geometry.py drag SWEEP.csv OUT.png
        the mean drag on the obstacle (CSV column obstacle_drag, in F0)
        against the drive, one line per alpha (seed means, each seed a dot),
        and the drag's share of the drive applied (obstacle_drag_share).
    /usr/bin/python3 plots/geometry.py field RUN.h5 OUT.png [--from T] [--cells NX]
        the bubbles of the last frame (fixed ones grey) under the velocity
        field averaged over the stored frames at t >= T: the mean velocity of
        the mobile bubbles in each grid cell (NX cells along x, square
        cells), as arrows. A picture from the frames, not the engine's
        analysis: its resolution is the frames' cadence.
    /usr/bin/python3 plots/geometry.py map RUN.h5 OUT.png
        the engine's Eulerian field of a run (analysis.field): the area
        fraction per cell as a colour map, the mean velocity as arrows, the
        fixed bubbles (walls, obstacle) drawn from the last frame, and the
        sections with their mean area flux.
    /usr/bin/python3 plots/geometry.py jamming SWEEP.csv OUT.png
        the virial pressure of static packings (CSV column pressure) against
        phi (geometry.phi), one colour per seed, and for each seed the line
        P = a (phi - phi_c) fitted by least squares to its jammed packings
        (P > 1e-6) within 0.04 of its lowest jammed phi; prints phi_c per
        seed and their mean with its standard error.
    /usr/bin/python3 plots/geometry.py layers RUN.h5 OUT.png [--from T] [--bin H]
        layering at the walls, from the frames at t >= T: the number
        density of mobile bubble centres in bins of H <R> (default 0.25)
        across the gap, over its mean in the central half, drawn against
        the distance from the nearer wall line (both walls folded); prints
        its extremes and standard deviation in windows of 2 <R> from the
        wall and in the central half (there: the measurement's noise).
    /usr/bin/python3 plots/geometry.py centre SWEEP.csv OUT.png
        the centreline velocity at the middle section (CSV column
        centreline_vx; in a constriction sweep, its narrowest section)
        against the realised drive, one line per alpha (seed means, each
        seed a dot), on log axes.
    /usr/bin/python3 plots/geometry.py flow SWEEP.csv [SWEEP.csv ...] OUT.png
        flow curves: the shear stress (CSV column shear_stress: the wall
        shear stress of a plane-Couette sweep, the virial one of a
        Lees-Edwards sweep) against the shear rate (shear_rate: the bulk
        rate between walls, the imposed one under Lees-Edwards), each run a
        dot (each file its marker and line style, filled for walls, open for
        Lees-Edwards), one colour per alpha, with the Herschel-Bulkley fit sigma = sigma_y + K
        gamma_dot^n of that alpha's runs (the grid search of `foamjam
        analyze`: n on 0.05 .. 2 by 1e-3, a line in gamma_dot^n).
    /usr/bin/python3 plots/geometry.py hopper SWEEP.h5 [SWEEP.h5 ...] OUT.png
        a hopper clogging study (its trials over every file given) (sweeps/geometry/hopper.json): per (w/d,
        g/F0, alpha) over its trials, the probability of a clog with its
        binomial standard error and the mean arch size at the first clog
        (standard error) against w/d, and the Kaplan-Meier survival of the
        number flowed out before the first clog (trials without one
        censored at their exits) at each gravity. Computed here from the
        jobs' /analysis/outflow (clog_exits, clog_arch, exit_time), apart
        from `foamjam analyze`'s table, which it should match.
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

from frames import read_frames  # noqa: E402


def by_alpha_drive(src, column, what):
    """The complete rows of a sweep CSV with `column` set, as {alpha: {realised
    F_d: [values]}} (alpha 0 without attraction); exits naming `what` if none."""
    rows = [r for r in csv.DictReader(open(src)) if r["status"] == "complete" and r.get(column)]
    if not rows:
        sys.exit(f"geometry.py: {src} has no complete run with {column} set ({what})")
    out = {}
    for r in rows:
        al = float(r.get("forces.attraction.alpha") or 0)
        out.setdefault(al, {}).setdefault(float(r["F_d_realised"] or r["F_d"]), []).append(float(r[column]))
    return dict(sorted(out.items()))


def drag(src, dst):
    groups = by_alpha_drive(src, "obstacle_drag", "an obstacle")
    shares = by_alpha_drive(src, "obstacle_drag_share", "an obstacle")
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    cmap = plt.get_cmap("viridis")
    for k, (al, by_F) in enumerate(groups.items()):
        c = cmap(k / max(1, len(groups) - 1))
        F = sorted(by_F)
        a.plot(F, [np.mean(by_F[f]) for f in F], "-o", color=c, ms=3, label=f"alpha = {al:g}")
        b.plot(F, [np.mean(shares[al][f]) for f in F], "-o", color=c, ms=3)
        for f in F:
            a.plot([f] * len(by_F[f]), by_F[f], ".", color=c, ms=2)
    a.set_xlabel("realised F_d")
    a.set_ylabel("drag on the obstacle [F0]")
    a.legend(fontsize=8)
    b.set_xlabel("realised F_d")
    b.set_ylabel("drag / drive applied")
    for ax in (a, b):
        ax.set_xscale("log")
    a.set_yscale("log")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


def centre(src, dst):
    groups = by_alpha_drive(src, "centreline_vx", "analysis.centreline")
    fig, ax = plt.subplots(figsize=(5, 3.8))
    cmap = plt.get_cmap("viridis")
    for k, (al, by_F) in enumerate(groups.items()):
        c = cmap(k / max(1, len(groups) - 1))
        F = sorted(by_F)
        ax.plot(F, [np.mean(by_F[f]) for f in F], "-o", color=c, ms=3, label=f"alpha = {al:g}")
        for f in F:
            ax.plot([f] * len(by_F[f]), by_F[f], ".", color=c, ms=2)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("realised F_d")
    ax.set_ylabel("centreline v_x, middle section (<R>/tau)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


def field(run, dst, t_from, nx):
    pos, vel, time, R, fixed, Lx, Ly = read_frames(run, "geometry.py")
    keep = np.nonzero(time >= t_from)[0]
    if len(keep) == 0:
        sys.exit(f"geometry.py: {run}: no frame at t >= {t_from}")
    h = Lx / nx
    ny = max(1, int(round(Ly / h)))
    sx, sy, n = np.zeros((ny, nx)), np.zeros((ny, nx)), np.zeros((ny, nx))
    mob = ~fixed
    for t in keep:
        x = np.mod(pos[t, mob, 0], Lx)
        y = pos[t, mob, 1]
        i = np.clip((x / h).astype(int), 0, nx - 1)
        j = np.clip((y / (Ly / ny)).astype(int), 0, ny - 1)
        np.add.at(sx, (j, i), vel[t, mob, 0])
        np.add.at(sy, (j, i), vel[t, mob, 1])
        np.add.at(n, (j, i), 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux, uy = sx / n, sy / n
    fig, ax = plt.subplots(figsize=(10, 10 * Ly / Lx + 0.8))
    last = keep[-1]
    x = np.mod(pos[last, :, 0], Lx)
    col = np.where(fixed[:, None], [[0.35, 0.35, 0.35, 1]], [[0.75, 0.82, 0.95, 1]])
    ax.add_collection(EllipseCollection(2 * R, 2 * R, np.zeros_like(R), offsets=np.c_[x, pos[last, :, 1]], units="xy",
                                        offset_transform=ax.transData, facecolors=col, edgecolors="none"))
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * h, (np.arange(ny) + 0.5) * Ly / ny)
    ok = n > 0
    ax.quiver(gx[ok], gy[ok], ux[ok], uy[ok], np.hypot(ux[ok], uy[ok]), cmap="magma", angles="xy", scale_units="xy",
              scale=np.nanmax(np.hypot(ux, uy)) / (0.9 * h) if np.any(ok) else 1)
    ax.set_xlim(0, Lx)
    ax.set_ylim(-1, Ly + 1)
    ax.set_aspect("equal")
    ax.set_title(f"{run}: mean velocity over {len(keep)} frames (t >= {time[keep[0]]:.0f}), bubbles at t = {time[last]:.0f}",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(dst, dpi=60)
    print(f"wrote {dst}")


def field_map(run, dst):
    import h5py
    try:
        f = h5py.File(run, "r")
    except OSError:
        sys.exit(f"geometry.py: {run}: no such file or not HDF5")
    if "analysis/field/vx" not in f:
        sys.exit(f"geometry.py: {run}: /analysis/field/vx is missing (the scene names no analysis.field)")
    g = f["analysis/field"]
    x, y, vx, vy, phi = g["x"][:], g["y"][:], g["vx"][:], g["vy"][:], g["area_fraction"][:]
    Lx, Ly = f["particles/bubbles/box/edges"][:]
    fig, ax = plt.subplots(figsize=(10, 10 * Ly / Lx + 0.8))
    hx, hy = Lx / len(x), Ly / len(y)
    im = ax.imshow(phi, origin="lower", extent=(0, Lx, 0, Ly), cmap="Blues", vmin=0, vmax=max(1.0, np.nanmax(phi)))
    fig.colorbar(im, ax=ax, shrink=0.8, label="area fraction")
    gx, gy = np.meshgrid(x, y)
    ok = np.isfinite(vx) & np.isfinite(vy)
    sp = np.hypot(vx[ok], vy[ok])
    if ok.any() and np.nanmax(sp) > 0:
        ax.quiver(gx[ok], gy[ok], vx[ok], vy[ok], sp, cmap="magma", angles="xy", scale_units="xy",
                  scale=np.nanmax(sp) / (0.9 * min(hx, hy)))
    fixed = f["particles/bubbles/fixed"][:].astype(bool)
    if fixed.any():
        pos = f["particles/bubbles/position/value"][-1]
        R = f["particles/bubbles/radius"][:]
        ax.add_collection(EllipseCollection(2 * R[fixed], 2 * R[fixed], np.zeros(fixed.sum()),
                                            offsets=np.c_[np.mod(pos[fixed, 0], Lx), pos[fixed, 1]], units="xy",
                                            offset_transform=ax.transData, facecolors="0.35", edgecolors="none"))
    if "section_flux" in g:
        for (x0, y0, x1, y1), q in zip(g["sections"][:], g["section_flux"][:]):
            ax.plot([x0 * Lx, x1 * Lx], [y0 * Ly, y1 * Ly], "-", color="C3", lw=1.5)
            ax.annotate(f"{q:.3g}", ((x0 + x1) / 2 * Lx, (y0 + y1) / 2 * Ly), color="C3", fontsize=8)
    ax.set_xlim(0, Lx)
    ax.set_ylim(-1, Ly + 1)
    ax.set_aspect("equal")
    ax.set_title(f"{run}: area fraction and mean velocity ({int(g.attrs['samples'])} samples); red: sections, area flux",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(dst, dpi=60)
    print(f"wrote {dst}")


def jamming(src, dst):
    rows = [r for r in csv.DictReader(open(src)) if r["status"] == "complete" and r.get("pressure")]
    if not rows:
        sys.exit(f"geometry.py: {src} has no complete run with a pressure (analysis.stress)")
    seeds = {}
    for r in rows:
        seeds.setdefault(r["seed"], []).append((float(r["geometry.phi"]), float(r["pressure"])))
    fig, ax = plt.subplots(figsize=(5, 3.6))
    cmap = plt.get_cmap("viridis")
    fits = []
    for k, (seed, pts) in enumerate(sorted(seeds.items())):
        pts.sort()
        phi = np.array([p for p, _ in pts])
        P = np.array([v for _, v in pts])
        c = cmap(k / max(1, len(seeds) - 1))
        ax.plot(phi, P, "o", color=c, ms=3)
        jammed = phi[P > 1e-6]
        sel = (P > 1e-6) & (phi <= (jammed.min() if len(jammed) else 0) + 0.04 + 1e-9)
        if sel.sum() < 2:
            continue
        a, b = np.polyfit(phi[sel], P[sel], 1)
        fits.append(-b / a)
        xs = np.linspace(-b / a, phi.max(), 20)
        ax.plot(xs, a * (xs - fits[-1]), "-", color=c, lw=0.8)
    if not fits:
        sys.exit(f"geometry.py: no seed in {src} has two jammed packings; cannot fit phi_c")
    m = float(np.mean(fits))
    sem = float(np.std(fits, ddof=1) / np.sqrt(len(fits))) if len(fits) > 1 else float("nan")
    ax.set_title(f"phi_c = {m:.3f} +- {sem:.3f} (mean of {len(fits)} seeds +- s.e.)", fontsize=9)
    ax.set_xlabel("phi")
    ax.set_ylabel("pressure (F0/<R>)")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"phi_c = {m:.4f} +- {sem:.4f} over {len(fits)} seeds: " + ", ".join(f"{v:.4f}" for v in fits))
    print(f"wrote {dst}")


def fit_hb(g, s):
    best = None
    for q in range(50, 2001):
        n = q * 1e-3
        x = g ** n
        K, sy = np.polyfit(x, s, 1)
        res = float(np.sum((K * x + sy - s) ** 2))
        if best is None or res < best[0]:
            best = (res, sy, K, n)
    return best[1:]


def flow(srcs, dst):
    """One panel, every sweep CSV of srcs overlaid, each file its marker and
    line style (filled for sheared walls, domain.speed; open for
    Lees-Edwards, domain.shear_rate; a geometry.phi column names its phi);
    one colour per alpha."""
    fig, ax = plt.subplots(figsize=(6.2, 4.6))
    cmap = plt.get_cmap("viridis")
    any_rows = False
    markers, lines = ["o", "s", "^", "D"], ["-", "--", ":", "-."]
    for fi, src in enumerate(srcs):
        rows = [r for r in csv.DictReader(open(src)) if r["status"] == "complete" and r.get("shear_stress")]
        if not rows:
            continue
        any_rows = True
        le = "domain.shear_rate" in rows[0]
        kind = "Lees-Edwards" if le else "walls"
        if rows[0].get("geometry.phi"):
            kind += f" (phi {float(rows[0]['geometry.phi']):g})"
        mk, ls = markers[fi % len(markers)], lines[fi % len(lines)]
        alphas = sorted({float(r.get("forces.attraction.alpha") or 0) for r in rows})
        for al in alphas:
            c = cmap(al / max(1.0, max(alphas)))
            sel = [r for r in rows if float(r.get("forces.attraction.alpha") or 0) == al]
            g = np.array([float(r["shear_rate"]) for r in sel])
            s_ = np.array([float(r["shear_stress"]) for r in sel])
            ok = (g > 0) & np.isfinite(s_)
            ax.plot(g[ok], s_[ok], mk, color=c, ms=3.5, mfc="none" if le else c)
            if ok.sum() >= 3:
                sy, K, n = fit_hb(g[ok], s_[ok])
                xs = np.geomspace(g[ok].min(), g[ok].max(), 60)
                ax.plot(xs, sy + K * xs ** n, ls, color=c, lw=1,
                        label=f"{kind}, alpha = {al:g}: sigma_y = {sy:.3g}, n = {n:.2f}")
                print(f"{kind} alpha {al:g}: sigma_y = {sy:.6g}, K = {K:.6g}, n = {n:.3f} ({int(ok.sum())} runs)")
    if not any_rows:
        sys.exit(f"geometry.py: {', '.join(srcs)} hold no complete run with a shear_stress (couette or lees_edwards)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("shear rate (1/tau): bulk (walls), imposed (Lees-Edwards)")
    ax.set_ylabel("shear stress (F0/<R>)")
    ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


def layers(run, dst, t_from, h):
    import h5py
    with h5py.File(run, "r") as f:
        b = f["particles/bubbles"]
        pos, t = b["position/value"][:], b["position/time"][:]
        fixed, Ly = b["fixed"][:] == 1, float(b["box/edges"][1])
    sel = t >= t_from
    if sel.sum() == 0:
        sys.exit(f"geometry.py: {run} has no frame at t >= {t_from}")
    y = pos[sel][:, ~fixed, 1].ravel()
    y = np.minimum(y, Ly - y)  # distance from the nearer wall line
    bins = np.linspace(0, Ly / 2, int(Ly / (2 * h)) + 1)  # bins of about h, the last ending at the centre
    n, _ = np.histogram(y, bins)
    mid = 0.5 * (bins[:-1] + bins[1:])
    n = n / (2 * h * sel.sum())
    r = n / n[mid > Ly / 4].mean()
    print(f"{run}: {int(sel.sum())} frames, bins of {h:g} <R>; centre density over the central half's")
    for w in range(0, 12, 2):
        m = (mid >= w) & (mid < w + 2)
        if w + 2 > Ly / 4 or not m.any():  # windows within the outer halves only
            break
        print(f"  {w:2d}-{w + 2:2d} <R> from the wall: max {r[m].max():.2f}, min {r[m].min():.2f}, sd {r[m].std():.3f}")
    print(f"  central half: sd {r[mid > Ly / 4].std():.3f} (the noise)")
    fig, ax = plt.subplots(figsize=(5.4, 3.2))
    ax.plot(mid, r, "-", lw=0.8)
    ax.axhline(1, color="k", lw=0.5)
    ax.set_xlabel("distance from the wall line (<R>)")
    ax.set_ylabel("centre density / central half's")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


def kaplan_meier(n, observed):
    """S after each distinct event value: (values, S)."""
    order = np.argsort(n, kind="stable")
    n, observed = np.asarray(n, float)[order], np.asarray(observed, bool)[order]
    xs, ss, S, k = [0.0], [1.0], 1.0, 0
    while k < len(n):
        m = n == n[k]
        at_risk = np.sum(n >= n[k])
        ev = np.sum(observed & m)
        if ev:
            S *= 1 - ev / at_risk
            xs.append(n[k])
            ss.append(S)
        k += int(np.sum(m))
    return np.array(xs), np.array(ss)


def hopper(srcs, dst):
    import h5py

    groups, g_of = {}, {}
    for src in srcs:
        with h5py.File(src, "r") as f:
            for j in f["jobs"]:
                g = f["jobs"][j]
                if "analysis/outflow/clog_start" not in g:
                    continue
                sc = json.loads(g["parameters/scene"][()].decode() if isinstance(g["parameters/scene"][()], bytes) else g["parameters/scene"][()])
                w_d = (sc["domain"]["exit_width"] - 2 * sc.get("walls", {}).get("radius", 1.0)) / 2
                att = sc["forces"].get("attraction")
                alpha = att.get("alpha", 0) if att else 0.0
                g_F0 = float(g["parameters"].attrs["F_p"]) / sc["forces"]["repulsion"].get("F0", 1.0)
                o = g["analysis/outflow"]
                clogged = len(o["clog_start"]) > 0
                flowed = o["clog_exits"][0] if clogged else len(o["exit_time"])
                arch = o["clog_arch"][0] if clogged else np.nan
                # One gravity group per drive setting (F_p differs by about 1 % with the box).
                key = (round(w_d, 3), sc["forces"]["drive"]["F_d"], alpha)
                groups.setdefault(key, []).append((clogged, flowed, arch))
                g_of.setdefault(key[1], []).append(g_F0)
    g_of = {F: float(f"{np.mean(v):.2g}") for F, v in g_of.items()}
    groups = {(w, g_of[F], a): t for (w, F, a), t in groups.items()}
    gravities = sorted({k[1] for k in groups})
    alphas = sorted({k[2] for k in groups})
    widths = sorted({k[0] for k in groups})
    colours = {a: c for a, c in zip(alphas, ["tab:blue", "tab:orange", "tab:red", "tab:green", "tab:purple"])}
    marks = {g: m for g, m in zip(gravities, ["o", "s", "^", "D"])}
    styles = {w: s for w, s in zip(widths, ["-", "--", ":", "-."])}
    fig, axs = plt.subplots(1, 2 + len(gravities), figsize=(4.2 * (2 + len(gravities)), 3.8))
    print(f"{'w/d':>6} {'g/F0':>8} {'alpha':>6} {'trials':>6} {'P_clog':>14} {'arch':>14}")
    for gF in gravities:
        for a in alphas:
            ws, ps, pe, am, ae = [], [], [], [], []
            for w in widths:
                t = groups.get((w, gF, a))
                if not t:
                    continue
                c = np.array([x[0] for x in t])
                p = c.mean()
                ar = np.array([x[2] for x in t if x[0]])
                ws.append(w)
                ps.append(p)
                pe.append(np.sqrt(p * (1 - p) / len(c)))
                am.append(ar.mean() if len(ar) else np.nan)
                ae.append(ar.std(ddof=1) / np.sqrt(len(ar)) if len(ar) > 1 else np.nan)
                print(f"{w:6.3g} {gF:8.3g} {a:6.3g} {len(c):6d} {p:8.3f} +- {pe[-1]:.2f} {am[-1]:8.3g} +- {ae[-1]:.2g}")
            lab = f"g/F0 {gF:g}, alpha {a:g}"
            axs[0].errorbar(ws, ps, yerr=pe, color=colours[a], marker=marks[gF], capsize=3, label=lab)
            axs[1].errorbar(ws, am, yerr=np.nan_to_num(ae), color=colours[a], marker=marks[gF], capsize=3, label=lab)
        ax = axs[2 + gravities.index(gF)]
        for a in alphas:
            for w in widths:
                t = groups.get((w, gF, a))
                if not t:
                    continue
                x, S = kaplan_meier([u[1] for u in t], [u[0] for u in t])
                ax.step(np.r_[x, max(u[1] for u in t)], np.r_[S, S[-1]], where="post", color=colours[a],
                        ls=styles[w], label=f"alpha {a:g}, w/d {w:g}")
        ax.set_xlabel("bubbles flowed out n")
        ax.set_ylabel("S(n): no clog yet")
        ax.set_ylim(-0.03, 1.03)
        ax.set_title(f"g/F0 = {gF:g}", fontsize=9)
        ax.legend(fontsize=6)
    axs[0].set_xlabel("w/d (exit's clear width / mean diameter)")
    axs[0].set_ylabel("clog probability per trial")
    axs[0].set_ylim(-0.05, 1.05)
    axs[0].legend(fontsize=6)
    axs[1].set_xlabel("w/d")
    axs[1].set_ylabel("bubbles in the clogging arch")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


def main():
    a = sys.argv[1:]
    if len(a) >= 3 and a[0] == "layers":
        t_from = float(a[a.index("--from") + 1]) if "--from" in a else 0.0
        h = float(a[a.index("--bin") + 1]) if "--bin" in a else 0.25
        return layers(a[1], a[2], t_from, h)
    if len(a) >= 3 and a[0] == "hopper":
        return hopper(a[1:-1], a[-1])
    if len(a) >= 3 and a[0] == "drag":
        return drag(a[1], a[2])
    if len(a) >= 3 and a[0] == "centre":
        return centre(a[1], a[2])
    if len(a) >= 3 and a[0] == "flow":
        return flow(a[1:-1], a[-1])
    if len(a) >= 3 and a[0] == "map":
        return field_map(a[1], a[2])
    if len(a) >= 3 and a[0] == "jamming":
        return jamming(a[1], a[2])
    if len(a) >= 3 and a[0] == "field":
        t_from = float(a[a.index("--from") + 1]) if "--from" in a else 0.0
        nx = int(a[a.index("--cells") + 1]) if "--cells" in a else 40
        return field(a[1], a[2], t_from, nx)
    sys.exit(__doc__)


if __name__ == "__main__":
    main()
