#!/usr/bin/python3
"""Movie frames of one foamjam run: bubbles coloured by speed (left) and the
contact network (pairs overlapping by more than 5 % of R_i + R_j, line
width by overlap; right), one PNG per stored frame.

    /usr/bin/python3 plots/movie.py RUN.h5 FRAME_DIR [--from T] [--max-frames N]

Assemble with ffmpeg (plots/make_movies.sh does both).
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402

from frames import read_frames  # noqa: E402


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        sys.exit("usage: movie.py RUN.h5 FRAME_DIR [--from T] [--max-frames N]")
    run, out = args[0], args[1]
    max_frames = int(args[args.index("--max-frames") + 1]) if "--max-frames" in args else 10**9
    t_from = float(args[args.index("--from") + 1]) if "--from" in args else -1.0
    os.makedirs(out, exist_ok=True)
    pos, vel, time, R, fixed, Lx, Ly = read_frames(run, "movie")
    keep = np.nonzero(time >= t_from)[0][:max_frames]
    pos, vel, time = pos[keep], vel[keep], time[keep]
    T = len(time)
    if T == 0:
        sys.exit(f"movie: {run}: no frame at t >= {t_from}")
    speed = np.linalg.norm(vel, axis=2)
    vmax = np.percentile(speed[:, ~fixed], 99) or 1.0
    for t in range(T):
        fig, (a, b) = plt.subplots(1, 2, figsize=(12, 12 * Ly / Lx / 2 + 1.0))
        x = np.mod(pos[t, :, 0], Lx)
        y = pos[t, :, 1]
        col = plt.cm.viridis(np.clip(speed[t] / vmax, 0, 1))
        col[fixed] = (0.6, 0.6, 0.6, 1)
        ec = EllipseCollection(2 * R, 2 * R, np.zeros_like(R), offsets=np.c_[x, y], units="xy", offset_transform=a.transData,
                               facecolors=col, edgecolors="none")
        a.add_collection(ec)
        a.set_title(f"t = {time[t]:.0f} tau, colour: speed / {vmax:.3g}", fontsize=8)
        # Contacts: minimum-image pairs within the overlap threshold.
        segs, widths = [], []
        for i in range(len(R)):
            dx = x[i] - x
            dx -= Lx * np.round(dx / Lx)
            dy = y[i] - y
            d = np.hypot(dx, dy)
            rel = (R[i] + R - d) / (R[i] + R)
            js = np.nonzero((rel > 0.05) & (np.arange(len(R)) > i))[0]
            for j in js:
                segs.append([(x[i], y[i]), (x[i] - dx[j], y[i] - dy[j])])
                widths.append(0.3 + 6 * rel[j])
        b.add_collection(LineCollection(segs, linewidths=widths, colors="k"))
        b.set_title(f"contact network ({len(segs)} contacts above 5 %)", fontsize=8)
        for ax in (a, b):
            ax.set_xlim(0, Lx); ax.set_ylim(0, Ly); ax.set_aspect("equal"); ax.set_xticks([]); ax.set_yticks([])
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"frame_{t:05d}.png"), dpi=80)
        plt.close(fig)
    print(f"wrote {T} frames to {out}")


if __name__ == "__main__":
    main()
