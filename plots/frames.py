"""Reading a foamjam run's frames (H5MD /particles/bubbles), for the plots."""
import os
import sys

import h5py


def read_frames(run, who):
    """Positions, velocities and times of the stored frames, the radii, the
    fixed flags and the box (Lx, Ly) of a run file; exits naming `who` and
    the missing dataset when the file lacks one."""
    if not os.path.isfile(run):
        sys.exit(f"{who}: {run}: no such file")
    with h5py.File(run, "r") as f:
        for d in ("particles/bubbles/position/value", "particles/bubbles/velocity/value", "particles/bubbles/radius",
                  "particles/bubbles/fixed", "particles/bubbles/box/edges"):
            if d not in f:
                sys.exit(f"{who}: {run}: /{d} is missing")
        pos = f["particles/bubbles/position/value"][:]
        vel = f["particles/bubbles/velocity/value"][:]
        time = f["particles/bubbles/position/time"][:]
        R = f["particles/bubbles/radius"][:]
        fixed = f["particles/bubbles/fixed"][:].astype(bool)
        Lx, Ly = f["particles/bubbles/box/edges"][:]
    return pos, vel, time, R, fixed, Lx, Ly
