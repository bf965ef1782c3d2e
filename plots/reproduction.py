#!/usr/bin/python3
"""REPRODUCTION.md's claims table, from the sweeps' CSVs.

    reproduction.py extract RUN_DIR CSV_DIR        # RUN_DIR/<sweep>.h5 + .csv -> CSV_DIR/<sweep>.csv
    reproduction.py table CSV_DIR OUT.md [--quick] # the table alone, rendered from CSV_DIR
    reproduction.py update CSV_DIR REPRODUCTION.md # rewrite the table between its markers
    reproduction.py check CSV_DIR MD [--quick]     # every number of the table against its CSV
    reproduction.py quick-sweeps OUT_DIR           # the reduced sweeps of `reproduce.sh --quick`

`extract` writes, for every sweep file RUN_DIR/<sweep>.h5, one CSV: the
summary CSV foamjam's sweep wrote beside it, joined by job with what
measures() reads from the jobs' groups (the scene's resolved alpha, F_d,
drive mode, N and seed; the centreline and flux at each x'; the profile's
plug-fit shear length; the largest broken count per sample; the
autocorrelation's decay times; the spectrum's centroid; the energies'
means over the measured window; the walls' normal and shear stress; the
ramp's force). It also derives collapse.csv (v_c at fixed F_d / F_d^u,
interpolated) from body_flow/unjam_body and flow/unjam, and ramp_pairs.csv
(each ramp beside the same seed's fresh-state F_d^u).

Each numeric cell of the table is a template whose numbers are
placeholders, `{SWEEP:COLUMN[key=value,...]|AGGREGATE:FORMAT}`: the rows of
CSV_DIR/SWEEP.csv whose status is complete and whose key columns equal the
values, the column aggregated (one, mean, cv = std/mean in %, min, max, n;
`COLUMN~KEY|slope`, `|intercept`, `|r2` for a least-squares line against
KEY), formatted. `{ratio(P, Q):FORMAT}` divides two placeholders. A number
written in a cell's own text must be one of its placeholders' key values
(the drive or alpha the numbers are at), so no number of a cell can be
typed by hand. `check` renders the table afresh and compares it with the
file's cell by cell, naming every number that differs and the CSV it comes
from; it fails on a missing CSV, column or row, and on any difference.
"""
import csv
import json
import math
import os
import re
import sys

BEGIN = "<!-- claims-table:begin (plots/reproduction.py update; do not edit by hand) -->"
END = "<!-- claims-table:end -->"

# Short keys of the placeholders' filters: the first column a CSV has.
KEYS = {
    "alpha": ["scene.alpha", "forces.attraction.alpha", "alpha"],
    "F_d": ["scene.F_d", "forces.drive.F_d", "F_d"],
    "mode": ["scene.mode", "forces.drive.mode"],
    "N": ["scene.N", "geometry.N"],
    "seed": ["scene.seed", "seed"],
}
NUM = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e-?\d+)?")


# ---------------------------------------------------------------- extract

def _h5():
    import h5py  # only extract needs it (check runs from the CSVs alone)
    return h5py


def _attr(g, name):
    v = g.attrs.get(name)
    if v is None:
        return ""
    v = v.decode() if isinstance(v, bytes) else v
    return v


def measures(job):
    """The per-job values the table reads from a job's groups."""
    import numpy as np
    scene = json.loads(job["parameters/scene"][()])
    out = {
        "scene.alpha": scene["forces"].get("attraction", {}).get("alpha", 0.0),
        "scene.F_d": scene["forces"].get("drive", {}).get("F_d", ""),
        "scene.mode": scene["forces"].get("drive", {}).get("mode", ""),
        "scene.N": scene["geometry"].get("N", ""),
        "scene.seed": scene.get("seed", ""),
    }
    a = job.get("analysis")
    if a is None:
        return out
    if "centreline" in a:
        xp = a["centreline/x_prime"][()]
        for k, x in enumerate(xp):
            out[f"v_c_{x:g}"] = float(a["centreline/mean"][k])
    if "flux" in a:
        for k, x in enumerate(a["flux/x_prime"][()]):
            out[f"flux_{x:g}"] = float(a["flux/mean"][k])
    if "velocity_profile" in a:
        out["shear_length"] = _attr(a["velocity_profile"], "fit_l")
    if "contact_changes" in a:
        g = a["contact_changes"]
        hv, hc = g["histogram_value"][()], g["histogram_count"][()]
        out["max_broken"] = float(hv[hc > 0].max()) if (hc > 0).any() else 0.0
        p = json.loads(_attr(g, "parameters"))
        out["contact"], out["hysteresis"] = p.get("contact", ""), p.get("hysteresis", "")
    if "autocorrelation" in a:
        g = a["autocorrelation"]
        out["fluctuation_form"] = _attr(g, "fluctuation")
        for k in ("decay_time", "decay_time_x", "decay_time_y"):
            out[k] = _attr(g, k)
    if "spectrum" in a:
        g = a["spectrum"]
        out["centroid"] = _attr(g, "centroid")
        out["centroid_err"] = _attr(g, "centroid_err")
        f, p = g["frequency"][()], g["power"][()]
        out["peak_frequency"] = float(f[1:][np.argmax(p[1:])]) if len(f) > 1 else ""
        out["lowest_frequency"] = float(f[1]) if len(f) > 1 else ""
    if "stress" in a and "wall_normal_top" in a["stress"].attrs:
        g = a["stress"]  # the two walls' mean normal and shear stress
        out["sigma_n"] = (float(_attr(g, "wall_normal_top")) + float(_attr(g, "wall_normal_bottom"))) / 2
        out["tau_w"] = (float(_attr(g, "wall_shear_top")) + float(_attr(g, "wall_shear_bottom"))) / 2
    if "ramp" in a:
        out["F_ramp"] = _attr(a["ramp"], "F_ramp")
        out["ramp_step"] = json.loads(_attr(a["ramp"], "parameters")).get("step", "")
    obs = job.get("observables")
    if obs is not None and "kinetic_energy" in obs:
        t = obs["kinetic_energy/time"][()]
        w = t >= t[0] + scene["run"]["transient"]  # the measured window only
        for name in ("kinetic_energy", "attractive_energy", "elastic_energy"):
            if name in obs:
                out[name] = float(obs[name + "/value"][()][w].mean())
    return out


def write_csv(path, rows):
    cols = []
    for r in rows:
        cols += [c for c in r if c not in cols]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, cols, restval="", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({c: ("%.10g" % v if isinstance(v, float) else v) for c, v in r.items()})
    print("wrote", path)


def extract_sweep(h5path, csvpath):
    h5py = _h5()
    summary = {r["job"]: r for r in csv.DictReader(open(csvpath))} if os.path.exists(csvpath) else {}
    rows = []
    with h5py.File(h5path, "r") as f:
        for name in sorted(f["jobs"]):
            g = f["jobs"][name]
            r = dict(summary.get(name, {"job": name, "status": _attr(g, "foamjam_status")}))
            if _attr(g, "foamjam_status") == "complete":
                r.update(measures(g))
            rows.append(r)
    return rows


def collapse(rows_flow, rows_unjam, targets=(5, 10, 15)):
    """v_c at F_d = x F_d^u(alpha), by linear interpolation in F_d between
    the flow sweep's drives (mean over seeds at each drive)."""
    fu, vc = {}, {}
    for r in ok(rows_unjam):
        fu.setdefault(float(r["scene.alpha"]), []).append(float(r["F_u"]))
    for r in ok(rows_flow):
        vc.setdefault(float(r["scene.alpha"]), {}).setdefault(float(r["scene.F_d"]), []).append(float(r["centreline_vx"]))
    out = []
    for a in sorted(set(fu) & set(vc)):
        u = sum(fu[a]) / len(fu[a])
        F = sorted(vc[a])
        V = [sum(vc[a][x]) / len(vc[a][x]) for x in F]
        for x in targets:
            d = x * u
            if not F[0] <= d <= F[-1]:
                continue
            k = max(i for i in range(len(F)) if F[i] <= d)
            k = min(k, len(F) - 2)
            v = V[k] + (V[k + 1] - V[k]) * (d - F[k]) / (F[k + 1] - F[k])
            out.append({"alpha": a, "x": x, "F_d_u": u, "F_d": d, "v_c": v, "status": "complete"})
    return out


def ramp_pairs(rows_ramp, rows_unjam):
    """Each ramp job beside the fresh-state F_d^u of the same alpha and seed:
    excess = F_ramp - F_d^u, and whether it is above (beyond_step) or below
    (below_step) by more than the ramp's step, the ramp's resolution
    (F_ramp is the first stage that flows)."""
    fresh = {(float(r["scene.alpha"]), int(r["scene.seed"])): float(r["F_u"]) for r in ok(rows_unjam)}
    out = []
    for r in ok(rows_ramp):
        key = (float(r["scene.alpha"]), int(r["scene.seed"]))
        if key in fresh and r.get("F_ramp", "") != "":
            ex = float(r["F_ramp"]) - fresh[key]
            out.append({"alpha": key[0], "seed": key[1], "F_ramp": float(r["F_ramp"]), "F_u": fresh[key],
                        "excess": ex, "beyond_step": int(ex > float(r["ramp_step"])),
                        "below_step": int(ex < -float(r["ramp_step"])), "status": "complete"})
    return out


def extract(run, dest):
    os.makedirs(dest, exist_ok=True)
    done = {}
    for name in sorted(os.listdir(run)):
        if name.endswith(".h5"):
            s = name[:-3]
            rows = extract_sweep(os.path.join(run, name), os.path.join(run, s + ".csv"))
            write_csv(os.path.join(dest, s + ".csv"), rows)
            done[s] = rows
    for drive, flow, unjam in (("body", "body_flow", "unjam_body"), ("inlet", "flow", "unjam")):
        if flow in done and unjam in done:
            rows = [dict(r, drive=drive) for r in collapse(done[flow], done[unjam])]
            done.setdefault("collapse", []).extend(rows)
    if "collapse" in done:
        write_csv(os.path.join(dest, "collapse.csv"), done["collapse"])
    pairs = []
    for drive, ramp, unjam in (("body", "body_ramp_long", "unjam_body"), ("inlet", "ramp_long", "unjam")):
        if ramp in done and unjam in done:
            pairs += [dict(r, drive=drive) for r in ramp_pairs(done[ramp], done[unjam])]
    if pairs:
        write_csv(os.path.join(dest, "ramp_pairs.csv"), pairs)


# ---------------------------------------------------------------- table

def ok(rows):
    return [r for r in rows if r.get("status") == "complete"]


class TableError(Exception):
    pass


class NoRows(TableError):
    """A placeholder selects no row (the quick sweeps lack some sizes)."""
    def __init__(self, keys, text):
        super().__init__(text)
        self.keys = keys


class Data:
    def __init__(self, root, lenient=()):
        # lenient: filter keys whose missing rows render as n/a (the quick
        # form runs other sizes than the table names)
        self.root, self.cache, self.lenient = root, {}, set(lenient)

    def rows(self, sweep):
        if sweep not in self.cache:
            path = os.path.join(self.root, sweep + ".csv")
            if not os.path.exists(path):
                raise TableError(f"{path} does not exist")
            self.cache[sweep] = list(csv.DictReader(open(path)))
        return self.cache[sweep]


def column(sweep, rows, key):
    for c in KEYS.get(key, [key]):
        if rows and c in rows[0]:
            return c
    raise TableError(f"{sweep}.csv has no column for '{key}' (tried {', '.join(KEYS.get(key, [key]))})")


def same(cell, want):
    try:
        return math.isclose(float(cell), float(want), rel_tol=1e-9, abs_tol=1e-12)
    except ValueError:
        return cell == want


def values(data, ref):
    """The rows' values of `SWEEP:COLUMN[filters]` (COLUMN may be a/b)."""
    m = re.fullmatch(r"(\w+):([\w.]+(?:/[\w.]+)?)(?:~(\w+))?(?:\[([^\]]*)\])?", ref.strip())
    if not m:
        raise TableError(f"cannot read the placeholder '{ref}'")
    sweep, col, against, filt = m.groups()
    every = data.rows(sweep)
    rows = ok(every)
    keys = []
    for kv in (filt or "").split(","):
        if kv.strip():
            k, v = kv.split("=")
            keys.append((k.strip(), v.strip()))
            c = column(sweep, every, k.strip())
            rows = [r for r in rows if same(r[c], v.strip())]
    if not rows:
        raise NoRows(keys, f"{sweep}.csv has no complete row with {filt}")
    parts = col.split("/")
    for p in parts:
        if p not in rows[0]:
            raise TableError(f"{sweep}.csv has no column '{p}'")
    def num(r, p):
        if r[p] == "":
            raise TableError(f"{sweep}.csv: job {r.get('job', '?')} has no value in '{p}'")
        return float(r[p])
    vals = [num(r, parts[0]) / num(r, parts[1]) if len(parts) == 2 else num(r, parts[0]) for r in rows]
    xs = [float(r[column(sweep, every, against)]) for r in rows] if against else None
    return vals, xs, keys, sweep


def aggregate(vals, xs, how, ref):
    n = len(vals)
    mean = sum(vals) / n
    if how == "one":
        if n != 1:
            raise TableError(f"'{ref}' selects {n} rows, not one")
        return vals[0]
    if how == "mean":
        return mean
    if how == "cv":
        if n < 2:
            raise TableError(f"'{ref}' needs two rows for a spread")
        return 100 * math.sqrt(sum((v - mean) ** 2 for v in vals) / (n - 1)) / mean
    if how in ("min", "max"):
        return min(vals) if how == "min" else max(vals)
    if how == "n":
        return n
    if how in ("slope", "intercept", "r2"):
        if xs is None:
            raise TableError(f"'{ref}' needs COLUMN~KEY for a fit")
        mx = sum(xs) / n
        sxx = sum((x - mx) ** 2 for x in xs)
        sxy = sum((x - mx) * (v - mean) for x, v in zip(xs, vals))
        b = sxy / sxx
        a = mean - b * mx
        if how == "slope":
            return b
        if how == "intercept":
            return a
        ss = sum((v - mean) ** 2 for v in vals)
        return 1 - sum((v - a - b * x) ** 2 for x, v in zip(xs, vals)) / ss
    raise TableError(f"unknown aggregate '{how}' in '{ref}'")


def evaluate(data, body):
    """A placeholder's value, the CSVs it read and its key values."""
    m = re.fullmatch(r"ratio\((.*)\)", body.strip())
    if m:
        args, depth, cut = m.group(1), 0, None
        for i, ch in enumerate(args):
            depth += (ch == "[") - (ch == "]")
            if ch == "," and depth == 0:
                cut = i
        if cut is None:
            raise TableError(f"ratio needs two placeholders: '{body}'")
        (p, sp, kp), (q, sq, kq) = evaluate(data, args[:cut]), evaluate(data, args[cut + 1:])
        return p / q, sp | sq, kp + kq
    ref, _, how = body.rpartition("|")
    try:
        vals, xs, keys, sweep = values(data, ref)
    except NoRows as e:
        if how.strip() != "n":
            raise
        return 0, {ref.split(":")[0].strip()}, e.keys  # counting: no row is a count of 0
    return aggregate(vals, xs, how.strip(), body), {sweep}, keys


PLACE = re.compile(r"\{([^{}]+?)(?::(\.?\d*[a-z%]?))?\}")


def render_cell(data, template, where):
    """The cell's text, with the (value text, CSV) of each placeholder."""
    out, pos, found, keyvals = [], 0, [], set()
    for m in PLACE.finditer(template):
        body, fmt = m.group(1), m.group(2) or "g"
        try:
            v, sweeps, keys = evaluate(data, body)
            text = format(v, fmt)
        except NoRows as e:
            if not data.lenient & {k for k, _ in e.keys}:
                raise
            v, sweeps, keys, text = None, set(), e.keys, "n/a"
        out.append(template[pos:m.start()])
        out.append(text)
        pos = m.end()
        found.append((text, sorted(sweeps)))
        keyvals |= {float(x) for _, x in keys if NUM.fullmatch(x)}
    out.append(template[pos:])
    literal = PLACE.sub(" ", template)
    for t in NUM.findall(literal):
        if float(t) not in keyvals:
            raise TableError(f"{where}: the number {t} is typed into the cell, not read from a CSV "
                             f"(only a placeholder's key value may be written: {sorted(keyvals)})")
    return "".join(out), found


# One row per claim of the paper, in the paper's order. Columns: the claim;
# the definition foamjam measures it with (its option); under the held
# (body-force) drive; under the paper's inlet drive; the verdict; figure;
# sweep and CSV. Numbers of the held, inlet and verdict cells are
# placeholders (see the module doc).
FIG = "docs/figures/paper_body/"
ROWS = [
    ("1", "F_d^u rises linearly with alpha from a non-zero intercept",
     "bisection of F_d to 1 % (`unjam.rel_tol`); jammed = every 20 tau window to the probe's end stuck (`unjam.criterion: persistent`); 5 seeds",
     "F_d^u {unjam_body:F_u[alpha=0]|mean:.4f} / {unjam_body:F_u[alpha=0.5]|mean:.4f} / {unjam_body:F_u[alpha=1]|mean:.4f} at alpha = 0 / 0.5 / 1; "
     "line {unjam_body:F_u~alpha|slope:.4f} alpha + {unjam_body:F_u~alpha|intercept:.4f}, R-squared {unjam_body:F_u~alpha|r2:.2f}",
     "F_d^u {unjam:F_u[alpha=0]|mean:.4f} / {unjam:F_u[alpha=0.5]|mean:.4f} / {unjam:F_u[alpha=1]|mean:.4f}; "
     "line {unjam:F_u~alpha|slope:.4f} alpha + {unjam:F_u~alpha|intercept:.4f}",
     "**partly**: a clear intercept and a rise, but F_d^u(1) / F_d^u(0) is only {ratio(unjam_body:F_u[alpha=1]|mean, unjam_body:F_u[alpha=0]|mean):.2f} and the seeds scatter about the line",
     FIG + "fig_collapse.png", "unjam_body, unjam"),
    ("1b", "F_d^u reproducible to < 2 % across initial states",
     "std/mean of F_d^u over 5 seeds; channel scaled at aspect 3; the size study with soft walls (`walls.backstop: false`), as it was run",
     "soft walls: {unjam_body_softwalls:F_u[N=1000,alpha=0]|cv:.1f} / {unjam_size:F_u[N=4000,alpha=0]|cv:.1f} / {unjam_size:F_u[N=16000,alpha=0]|cv:.1f} % at alpha = 0, "
     "{unjam_body_softwalls:F_u[N=1000,alpha=1]|cv:.1f} / {unjam_size:F_u[N=4000,alpha=1]|cv:.1f} / {unjam_size:F_u[N=16000,alpha=1]|cv:.1f} % at alpha = 1, for N = 1000 / 4000 / 16000; "
     "with the backstop at N = 1000: {unjam_body:F_u[N=1000,alpha=0]|cv:.1f} % (alpha = 0), {unjam_body:F_u[N=1000,alpha=1]|cv:.1f} % (alpha = 1)",
     "{unjam:F_u[N=1000,alpha=0]|cv:.1f} % (alpha = 0), {unjam:F_u[N=1000,alpha=1]|cv:.1f} % (alpha = 1)",
     "**not reproduced**: several times the paper's spread at every size measured, and without attraction it does not fall with size (a threshold set by the weakest region)",
     FIG + "fig_claim1b_seed_spread.png", "unjam_body_softwalls, unjam_size, unjam_body, unjam"),
    ("1c", "the scale: F_d^u ~ 0.5 at alpha = 1 (stick-slip at 0.5, steady at 0.9)",
     "as 1; wall stress ratio mu_wall = tau_w / sigma_n (`analysis.stress`)",
     "F_d^u {unjam_body:F_u[alpha=1]|mean:.3f} at alpha = 1; mu_wall {stress:mu_wall[mode=body,alpha=1,F_d=0.05]|mean:.2f} at F_d = 0.05, "
     "{stress:mu_wall[mode=body,alpha=1,F_d=0.5]|mean:.2f} at F_d = 0.5 (flowing at v_c {stress:centreline_vx[mode=body,alpha=1,F_d=0.5]|mean:.2f})",
     "F_d^u {unjam:F_u[alpha=1]|mean:.3f} at alpha = 1",
     "**not reproduced**: F_d^u is about ten times lower; only the inlet length H moves it much (section \"The scale question\")",
     FIG + "fig_centreline_alpha.png", "unjam_body, stress, unjam"),
    ("2", "stick-slip just above F_d^u: the velocity fluctuation drops abruptly, more sharply for larger alpha, not at alpha = 0",
     "std/mean of the centreline v_x at x' = 0.5 (`analysis.centreline`); its sampling floor (`noise_floor`)",
     "alpha = 1: {body_flow_near:fluctuation[alpha=1,F_d=0.03]|mean:.2f}, {body_flow_near:fluctuation[alpha=1,F_d=0.05]|mean:.2f}, {body_flow_near:fluctuation[alpha=1,F_d=0.08]|mean:.2f}, {body_flow_near:fluctuation[alpha=1,F_d=0.15]|mean:.2f} at F_d = 0.03, 0.05, 0.08, 0.15; "
     "alpha = 0: {body_flow_near:fluctuation[alpha=0,F_d=0.03]|mean:.2f}, {body_flow_near:fluctuation[alpha=0,F_d=0.05]|mean:.2f}, {body_flow_near:fluctuation[alpha=0,F_d=0.08]|mean:.2f}, {body_flow_near:fluctuation[alpha=0,F_d=0.15]|mean:.2f}; "
     "{body_flow_near:fluctuation/noise_floor|min:.0f}-{body_flow_near:fluctuation/noise_floor|max:.0f}x the floor",
     "alpha = 1: {flow_near:fluctuation[alpha=1,F_d=0.03]|mean:.2f}, {flow_near:fluctuation[alpha=1,F_d=0.05]|mean:.2f}, {flow_near:fluctuation[alpha=1,F_d=0.08]|mean:.2f}, {flow_near:fluctuation[alpha=1,F_d=0.15]|mean:.2f}; "
     "alpha = 0: {flow_near:fluctuation[alpha=0,F_d=0.03]|mean:.2f}, {flow_near:fluctuation[alpha=0,F_d=0.05]|mean:.2f}, {flow_near:fluctuation[alpha=0,F_d=0.08]|mean:.2f}, {flow_near:fluctuation[alpha=0,F_d=0.15]|mean:.2f}",
     "**partly**: large just above F_d^u and larger with attraction, but falling steadily, not abruptly, and without attraction too; collective motion, far above the sampling floor",
     FIG + "fig_claim2_fluctuation.png", "body_flow_near, flow_near"),
    ("3", "elastic-energy spectrum peaked at low frequency in stick-slip (F_d = 0.5), broad at higher frequency when steady (0.9)",
     "Welch spectrum of the elastic energy, 50 tau Hann segments, 50 % overlap (`analysis.spectrum.method: welch`); its centroid; alpha = 1",
     "centroid {body_spectrum_welch:centroid[F_d=0.07]|mean:.4f}, {body_spectrum_welch:centroid[F_d=0.5]|mean:.4f}, {body_spectrum_welch:centroid[F_d=0.9]|mean:.4f} / tau at F_d = 0.07, 0.5, 0.9 "
     "(error {body_spectrum_welch:centroid_err[F_d=0.9]|mean:.4f} at 0.9); the peak is the lowest resolved bin at every drive (peak / lowest frequency {body_spectrum_welch:peak_frequency/lowest_frequency|min:.0f} to {body_spectrum_welch:peak_frequency/lowest_frequency|max:.0f})",
     "periodogram centroid {energy:centroid[F_d=0.5]|one:.4f} and {energy:centroid[F_d=0.9]|one:.4f} / tau at F_d = 0.5, 0.9",
     "**partly**: the weight moves to higher frequency with the drive, but the spectrum is red, with no low-frequency peak at any drive",
     FIG + "fig_claim3_welch.png", "body_spectrum_welch, energy"),
    ("4", "elastic energy alike at 0.5 and 0.9, kinetic ten times larger at 0.9, kinetic ~ attractive at 0.5",
     "means over the measured window of the kinetic, attractive and elastic energy (observables); alpha = 1",
     "kinetic / attractive / elastic {body_energy:kinetic_energy[F_d=0.5]|one:.2f} / {body_energy:attractive_energy[F_d=0.5]|one:.3f} / {body_energy:elastic_energy[F_d=0.5]|one:.1f} at F_d = 0.5, "
     "{body_energy:kinetic_energy[F_d=0.9]|one:.2f} / {body_energy:attractive_energy[F_d=0.9]|one:.3f} / {body_energy:elastic_energy[F_d=0.9]|one:.1f} at 0.9",
     "{energy:kinetic_energy[F_d=0.5]|one:.2f} / {energy:attractive_energy[F_d=0.5]|one:.3f} / {energy:elastic_energy[F_d=0.5]|one:.1f} at 0.5, "
     "{energy:kinetic_energy[F_d=0.9]|one:.2f} / {energy:attractive_energy[F_d=0.9]|one:.3f} / {energy:elastic_energy[F_d=0.9]|one:.1f} at 0.9",
     "**partly**: kinetic grows {ratio(body_energy:kinetic_energy[F_d=0.9]|one, body_energy:kinetic_energy[F_d=0.5]|one):.1f}x and elastic {ratio(body_energy:elastic_energy[F_d=0.9]|one, body_energy:elastic_energy[F_d=0.5]|one):.2f}x from 0.5 to 0.9, but at 0.5 kinetic is already {ratio(body_energy:kinetic_energy[F_d=0.5]|one, body_energy:attractive_energy[F_d=0.5]|one):.0f}x the attractive energy",
     FIG + "fig_attractive_vs_kinetic.png", "body_energy, energy"),
    ("5", "the velocity autocorrelation at F_d = 0.8 decays more slowly with larger alpha",
     "1/e time of the normalised autocorrelation of each bubble's velocity fluctuation about its own time mean (`analysis.autocorrelation.fluctuation: per_bubble`); mean of 2 seeds",
     "at F_d = 0.8: {body_autocorrelation:decay_time[fluctuation_form=per_bubble,F_d=0.8,alpha=0]|mean:.1f}, {body_autocorrelation:decay_time[fluctuation_form=per_bubble,F_d=0.8,alpha=0.5]|mean:.1f}, {body_autocorrelation:decay_time[fluctuation_form=per_bubble,F_d=0.8,alpha=1]|mean:.1f} tau at alpha = 0, 0.5, 1; "
     "at 0.1: {body_autocorrelation:decay_time[fluctuation_form=per_bubble,F_d=0.1,alpha=0]|mean:.1f}, {body_autocorrelation:decay_time[fluctuation_form=per_bubble,F_d=0.1,alpha=0.5]|mean:.1f}, {body_autocorrelation:decay_time[fluctuation_form=per_bubble,F_d=0.1,alpha=1]|mean:.1f} tau",
     "(instantaneous-mean form) at 0.8: {energy:decay_time[F_d=0.8,alpha=0]|one:.2f}, {energy:decay_time[F_d=0.8,alpha=0.5]|one:.2f}, {energy:decay_time[F_d=0.8,alpha=1]|one:.2f} tau",
     "**not reproduced**: at a given drive the decay does not slow with alpha",
     FIG + "fig_claim5_autocorrelation.png", "body_autocorrelation, energy"),
    ("6", "fewer contacts break per step with larger alpha at a given F_d",
     "pairs leaving contact per step, contact = within the attraction band (delta >= -eps) with 0.01 <R> hysteresis (`analysis.contact_changes.contact: band`); T1s of the power triangulation (`analysis.neighbour_changes`)",
     "band, broken per step at F_d = 0.8: {body_contacts:contacts_broken[contact=band,F_d=0.8,alpha=0]|mean:.3f} (alpha = 0) to {body_contacts:contacts_broken[contact=band,F_d=0.8,alpha=1]|mean:.3f} (alpha = 1); at 0.1: {body_contacts:contacts_broken[contact=band,F_d=0.1,alpha=0]|mean:.3f} to {body_contacts:contacts_broken[contact=band,F_d=0.1,alpha=1]|mean:.3f}; "
     "overlaps at 0.8: {body_contacts:contacts_broken[contact=overlap,F_d=0.8,alpha=0]|mean:.3f} to {body_contacts:contacts_broken[contact=overlap,F_d=0.8,alpha=1]|mean:.3f}; "
     "T1s per step at 0.1: {body_t1:neighbour_changes[F_d=0.1,alpha=0]|mean:.4f} to {body_t1:neighbour_changes[F_d=0.1,alpha=1]|mean:.4f}",
     "overlaps (no hysteresis) at F_d = 0.1: {flow:contacts_broken[F_d=0.1,alpha=0]|mean:.3f} (alpha = 0) to {flow:contacts_broken[F_d=0.1,alpha=1]|mean:.3f} (alpha = 1)",
     "**reproduced with band contacts and with T1s**, not with overlaps: the definition decides",
     FIG + "fig_claim6_changes.png", "body_contacts, body_t1, flow"),
    ("6b", "the distribution of contact changes per step widens with F_d (alpha = 1)",
     "largest number of overlaps broken in one step (`analysis.contact_changes` histogram), 2 seeds",
     "{body_flow:max_broken[alpha=1,F_d=0.1]|max:.0f} at F_d = 0.1, {body_flow:max_broken[alpha=1,F_d=0.5]|max:.0f} at 0.5, {body_flow:max_broken[alpha=1,F_d=1]|max:.0f} at 1",
     "{flow:max_broken[alpha=1,F_d=0.1]|max:.0f} at F_d = 0.1, {flow:max_broken[alpha=1,F_d=1]|max:.0f} at 1",
     "**reproduced**: the tail extends with the drive",
     FIG + "fig_contact_change_distribution.png", "body_flow, flow"),
    ("7", "the centreline velocity rises downstream, more at higher F_d, at constant flux",
     "mean v_x of the bubbles with |x' - x'_k| <= 0.05 and |y - Ly/2| <= 0.1 Ly at x'_k = 0.25, 0.5, 0.75 (`analysis.centreline`); area flux through the same sections (`analysis.flux`); alpha = 1",
     "at F_d = 0.5: {body_flow:v_c_0.25[alpha=1,F_d=0.5]|mean:.3f} / {body_flow:v_c_0.5[alpha=1,F_d=0.5]|mean:.3f} / {body_flow:v_c_0.75[alpha=1,F_d=0.5]|mean:.3f}; at 1: {body_flow:v_c_0.25[alpha=1,F_d=1]|mean:.3f} / {body_flow:v_c_0.5[alpha=1,F_d=1]|mean:.3f} / {body_flow:v_c_0.75[alpha=1,F_d=1]|mean:.3f}",
     "at 0.5: {flow:v_c_0.25[alpha=1,F_d=0.5]|mean:.3f} / {flow:v_c_0.5[alpha=1,F_d=0.5]|mean:.3f} / {flow:v_c_0.75[alpha=1,F_d=0.5]|mean:.3f}; flux {flow:flux_0.25[alpha=1,F_d=0.5]|mean:.2f} / {flow:flux_0.5[alpha=1,F_d=0.5]|mean:.2f} / {flow:flux_0.75[alpha=1,F_d=0.5]|mean:.2f}",
     "**not with a uniform drive**: the rise belongs to the inlet drive (the flow speeds up away from where it is pushed)",
     FIG + "fig_centreline_xprime.png", "body_flow, flow"),
    ("8", "profiles scaled by v_c are plug-like; the shear spreads inwards as F_d grows",
     "shear length l of the fit V - A (e^(-y/l) + e^(-(Ly - y)/l)) to the profile (`analysis.velocity_profile.fit`), Ly = 34.7; alpha = 1",
     "l = {body_flow:shear_length[alpha=1,F_d=0.1]|mean:.1f}, {body_flow:shear_length[alpha=1,F_d=0.5]|mean:.1f}, {body_flow:shear_length[alpha=1,F_d=1]|mean:.1f} at F_d = 0.1, 0.5, 1",
     "l = {flow:shear_length[alpha=1,F_d=0.1]|mean:.1f}, {flow:shear_length[alpha=1,F_d=0.5]|mean:.1f}, {flow:shear_length[alpha=1,F_d=1]|mean:.1f}",
     "**reproduced**: a plug whose sheared layers widen with the drive",
     FIG + "fig_profiles.png", "body_flow, flow"),
    ("9", "the unjamming force ramped from a jammed, driven state exceeds F_d^u",
     "jam at F_d = 0.01, raise by 0.004 every 500 tau (a probe's length) until a stage flows (`kind: ramp`); against the same seed's F_d^u; 2 seeds (ramp_pairs.csv)",
     "ramped {ramp_pairs:F_ramp[drive=body,alpha=0]|mean:.3f} / {ramp_pairs:F_ramp[drive=body,alpha=0.5]|mean:.3f} / {ramp_pairs:F_ramp[drive=body,alpha=1]|mean:.3f} at alpha = 0 / 0.5 / 1, "
     "against F_d^u {ramp_pairs:F_u[drive=body,alpha=0]|mean:.3f} / {ramp_pairs:F_u[drive=body,alpha=0.5]|mean:.3f} / {ramp_pairs:F_u[drive=body,alpha=1]|mean:.3f}; "
     "above it by more than the step in {ramp_pairs:excess[drive=body,beyond_step=1]|n} of {ramp_pairs:excess[drive=body]|n} pairs, below by more in {ramp_pairs:excess[drive=body,below_step=1]|n}",
     "ramped {ramp_pairs:F_ramp[drive=inlet,alpha=0]|mean:.3f} / {ramp_pairs:F_ramp[drive=inlet,alpha=0.5]|mean:.3f} / {ramp_pairs:F_ramp[drive=inlet,alpha=1]|mean:.3f}, "
     "against {ramp_pairs:F_u[drive=inlet,alpha=0]|mean:.3f} / {ramp_pairs:F_u[drive=inlet,alpha=0.5]|mean:.3f} / {ramp_pairs:F_u[drive=inlet,alpha=1]|mean:.3f}; "
     "above by more than the step in {ramp_pairs:excess[drive=inlet,beyond_step=1]|n} of {ramp_pairs:excess[drive=inlet]|n}, below by more in {ramp_pairs:excess[drive=inlet,below_step=1]|n}",
     "**partly**: higher on average, but pair by pair the ramped force is above the same seed's F_d^u by more than the ramp's step in {ramp_pairs:excess[drive=body,beyond_step=1]|n} of {ramp_pairs:excess[drive=body]|n} and below it by more than the step in {ramp_pairs:excess[drive=body,below_step=1]|n}: history moves a packing's unjamming force, not always upwards",
     FIG + "fig_ramp_long.png", "ramp_pairs, body_ramp_long, unjam_body, ramp_long, unjam"),
    ("10", "the mobility collapses against F_d / F_d^u at higher drives",
     "v_c at F_d = x F_d^u(alpha), interpolated between the flow sweep's drives (collapse.csv)",
     "at F_d / F_d^u = 10: v_c {collapse:v_c[drive=body,x=10,alpha=0]|one:.3f} (alpha = 0), {collapse:v_c[drive=body,x=10,alpha=0.5]|one:.3f} (0.5), {collapse:v_c[drive=body,x=10,alpha=1]|one:.3f} (1)",
     "at F_d / F_d^u = 10: {collapse:v_c[drive=inlet,x=10,alpha=0]|one:.3f}, {collapse:v_c[drive=inlet,x=10,alpha=0.5]|one:.3f}, {collapse:v_c[drive=inlet,x=10,alpha=1]|one:.3f}",
     "**not reproduced**: at a given F_d / F_d^u, alpha = 1 flows {ratio(collapse:v_c[drive=body,x=10,alpha=1]|one, collapse:v_c[drive=body,x=10,alpha=0]|one):.2f} times as fast as alpha = 0",
     FIG + "fig_collapse.png", "collapse, body_flow, unjam_body"),
    ("11", "attraction lowers the flow at a given drive",
     "centreline v_x at x' = 0.5 (`analysis.centreline`), mean of 2 seeds",
     "at F_d = 0.5: {body_flow:centreline_vx[F_d=0.5,alpha=0]|mean:.3f} / {body_flow:centreline_vx[F_d=0.5,alpha=0.5]|mean:.3f} / {body_flow:centreline_vx[F_d=0.5,alpha=1]|mean:.3f} at alpha = 0 / 0.5 / 1; "
     "at 0.1: {body_flow:centreline_vx[F_d=0.1,alpha=0]|mean:.4f} / {body_flow:centreline_vx[F_d=0.1,alpha=0.5]|mean:.4f} / {body_flow:centreline_vx[F_d=0.1,alpha=1]|mean:.4f}",
     "at 0.5: {flow:centreline_vx[F_d=0.5,alpha=0]|mean:.3f} / {flow:centreline_vx[F_d=0.5,alpha=0.5]|mean:.3f} / {flow:centreline_vx[F_d=0.5,alpha=1]|mean:.3f}",
     "**reproduced**, weakly far above F_d^u: v_c(1) / v_c(0) is {ratio(body_flow:centreline_vx[F_d=0.5,alpha=1]|mean, body_flow:centreline_vx[F_d=0.5,alpha=0]|mean):.2f} at 0.5, {ratio(body_flow:centreline_vx[F_d=0.1,alpha=1]|mean, body_flow:centreline_vx[F_d=0.1,alpha=0]|mean):.2f} at 0.1",
     FIG + "fig_centreline_alpha.png", "body_flow, flow"),
]
HEAD = ["#", "claim of the paper", "measured as (option)", "held drive (body force)", "paper's inlet drive",
        "verdict", "figure", "sweep (`sweeps/paper/`) and CSV (`docs/reproduction/`)"]
CHECKED = (3, 4, 5)  # the columns whose numbers come from the CSVs


def data_cell(names):
    return ", ".join(f"`{n}`" for n in names.split(", "))


DERIVED = {"collapse", "ramp_pairs"}  # CSVs this script derives from others (no sweep of their own)
SWEEP_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "sweeps", "paper")


def render(data):
    """The table as markdown lines, and per row the placeholders' values."""
    lines = ["| " + " | ".join(HEAD) + " |", "|" + " --- |" * len(HEAD)]
    found = []
    for row in ROWS:
        cells = list(row[:6])
        vals = {}
        for k in CHECKED:
            cells[k], vals[k] = render_cell(data, row[k], f"claim {row[0]}, column '{HEAD[k]}'")
        # The data column names every CSV the row reads, each with its sweep.
        named = row[7].split(", ")
        read = {s for k in CHECKED for _, ss in vals[k] for s in ss}
        if read - set(named):
            raise TableError(f"claim {row[0]} reads {', '.join(sorted(read - set(named)))} but does not name it")
        for n in named:
            data.rows(n)
            if n not in DERIVED and not os.path.exists(os.path.join(SWEEP_DIR, n + ".json")):
                raise TableError(f"claim {row[0]} names the sweep {n}, and sweeps/paper/{n}.json does not exist")
        cells.append(f"`{row[6]}`")
        cells.append(data_cell(row[7]))
        lines.append("| " + " | ".join(cells) + " |")
        found.append(vals)
    return lines, found


def table_of(md_text, path):
    if BEGIN not in md_text or END not in md_text:
        raise TableError(f"{path}: the markers of the claims table are missing ({BEGIN} ... {END})")
    inner = md_text.split(BEGIN, 1)[1].split(END, 1)[0]
    return [ln for ln in inner.strip("\n").split("\n") if ln.strip()]


def split_row(line):
    return [c.strip() for c in line.strip().strip("|").split(" | ")]


def check(csvdir, md, lenient=()):
    data = Data(csvdir, lenient)
    want, found = render(data)
    have = table_of(open(md).read(), md)
    errors = []
    if len(have) != len(want):
        errors.append(f"{md}: the table has {len(have)} lines; the CSVs give {len(want)} (one per claim)")
    for k, (h, w) in enumerate(zip(have, want)):
        if h == w:
            continue
        hc, wc = split_row(h), split_row(w)
        if k < 2 or len(hc) != len(wc):
            errors.append(f"{md}: table line {k + 1} differs from the rendered one:\n  file: {h}\n  want: {w}")
            continue
        claim = wc[0]
        for j, (a, b) in enumerate(zip(hc, wc)):
            if a == b:
                continue
            na, nb = NUM.findall(a), NUM.findall(b)
            bad = [(x, y) for x, y in zip(na, nb) if x != y]
            if j in CHECKED and bad and len(na) == len(nb):
                srcs = {t: s for t, s in found[k - 2][j]}
                for x, y in bad:
                    errors.append(f"{md}: claim {claim}, '{HEAD[j]}': {x} where {', '.join(s + '.csv' for s in srcs.get(y, ['the CSVs']))} gives {y}")
            else:
                errors.append(f"{md}: claim {claim}, '{HEAD[j]}' differs:\n  file: {a}\n  want: {b}")
    return errors


def update(csvdir, md):
    lines, _ = render(Data(csvdir))
    text = open(md).read()
    table_of(text, md)
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    with open(md, "w") as f:
        f.write(head + BEGIN + "\n" + "\n".join(lines) + "\n" + END + tail)
    print("updated the claims table of", md)


# ---------------------------------------------------------------- quick

# The sweeps the table reads, each run in full by `reproduce.sh`; the quick
# form runs each on a 200-bubble channel for 10 + 100 tau (ramp stages of
# 50 tau, at most 2 seeds), so the whole pipeline runs in minutes. Its
# numbers are not the paper's size and only show that every step works.
TABLE_SWEEPS = ["unjam_body", "unjam_body_softwalls", "unjam", "stress", "body_flow_near", "flow_near", "body_spectrum_welch", "energy",
                "body_energy", "body_autocorrelation", "body_contacts", "body_t1", "flow", "body_flow", "ramp",
                "body_ramp", "ramp_long", "body_ramp_long", "unjam_size"]


def quick_sweeps(out):
    here = os.path.dirname(os.path.abspath(__file__))
    src = os.path.join(here, "..", "sweeps", "paper")
    os.makedirs(out, exist_ok=True)
    for s in TABLE_SWEEPS:
        sw = json.load(open(os.path.join(src, s + ".json")))
        sw["description"] = "reduced form of sweeps/paper/%s.json for reproduce.sh --quick: " % s + sw["description"]
        sw["base"] = os.path.normpath(os.path.join(src, sw["base"]))
        axes = sw.setdefault("axes", {}) if "jobs" not in sw or "axes" in sw else None
        small = {"run.transient": 10, "run.measure": 100}
        small["geometry.N"] = 400 if s == "unjam_size" else 200
        if "energy" in os.path.basename(sw["base"]):
            small["analysis.contact_network.times"] = [100]
        if axes is not None:
            for k, v in small.items():
                axes[k] = [v] if k != "geometry.N" or s != "unjam_size" else [400, 800]
        else:  # a list of jobs: the reduction goes into each job
            sw["jobs"] = [dict(j, **small) for j in sw["jobs"]]
        if "seeds" in sw:
            sw["seeds"] = min(sw["seeds"], 2)
        if "ramp" in sw:
            sw["ramp"]["duration"] = min(sw["ramp"]["duration"], 50)
        with open(os.path.join(out, s + ".json"), "w") as f:
            json.dump(sw, f, indent=1)
    print("wrote", len(TABLE_SWEEPS), "reduced sweeps to", out)


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    cmd, args = argv[1], [a for a in argv[2:] if a != "--quick"]
    # The quick sweeps run other sizes than the table names.
    lenient = ["N"] if "--quick" in argv[2:] else []
    try:
        if cmd == "extract" and len(args) == 2:
            extract(*args)
        elif cmd == "table" and len(args) == 2:
            lines, _ = render(Data(args[0], lenient))
            open(args[1], "w").write(BEGIN + "\n" + "\n".join(lines) + "\n" + END + "\n")
            print("wrote", args[1])
        elif cmd == "update" and len(args) == 2:
            update(*args)
        elif cmd == "check" and len(args) == 2:
            errors = check(*args, lenient)
            if errors:
                print("\n".join(errors), file=sys.stderr)
                sys.exit(f"reproduction: {len(errors)} cell(s) of the claims table disagree with their CSVs")
            print(f"reproduction: every number of the claims table of {args[1]} matches its CSV in {args[0]}")
        elif cmd == "quick-sweeps" and len(args) == 1:
            quick_sweeps(args[0])
        else:
            sys.exit(__doc__)
    except TableError as e:
        sys.exit(f"reproduction: {e}")


if __name__ == "__main__":
    main(sys.argv)
