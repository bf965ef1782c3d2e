#!/usr/bin/python3
"""Compare two foamjam HDF5 files object by object: every dataset's values
and every attribute, except under groups named in --exclude (default
run_info: wall times and thread counts). Prints the counts compared and
the first differences; exit 0 when equal, 1 when not. Given two
directories, compares every *.h5 file of A with its namesake in B.
Usage: bench/h5_equal.py A.h5|DIR B.h5|DIR [--exclude NAME ...]"""
import argparse
import os
import sys

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("a")
ap.add_argument("b")
ap.add_argument("--exclude", nargs="*", default=["run_info"])
args = ap.parse_args()
skip = set(args.exclude)
counts = {"groups": 0, "datasets": 0, "attributes": 0}
diffs = []


def same_value(x, y):
    x, y = np.asarray(x), np.asarray(y)
    return x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()


def attrs(p, ga, gb):
    if sorted(ga.attrs) != sorted(gb.attrs):
        diffs.append(f"{p}: attribute names {sorted(ga.attrs)} vs {sorted(gb.attrs)}")
        return
    for k in ga.attrs:
        counts["attributes"] += 1
        if not same_value(ga.attrs[k], gb.attrs[k]):
            diffs.append(f"{p}@{k}")


def walk(p, ga, gb):
    counts["groups"] += 1
    attrs(p, ga, gb)
    na = sorted(k for k in ga if k not in skip)
    nb = sorted(k for k in gb if k not in skip)
    if na != nb:
        diffs.append(f"{p}: members differ: {sorted(set(na) ^ set(nb))[:5]}")
        return
    for k in na:
        oa, ob = ga[k], gb[k]
        q = f"{p.rstrip('/')}/{k}"
        if isinstance(oa, h5py.Group) and isinstance(ob, h5py.Group):
            walk(q, oa, ob)
        elif isinstance(oa, h5py.Dataset) and isinstance(ob, h5py.Dataset):
            counts["datasets"] += 1
            attrs(q, oa, ob)
            if not same_value(oa[()], ob[()]):
                diffs.append(q)
        else:
            diffs.append(f"{q}: a group in one file, a dataset in the other")
        if len(diffs) > 20:
            return


if os.path.isdir(args.a):
    names = sorted(n for n in os.listdir(args.a) if n.endswith(".h5"))
    if sorted(n for n in os.listdir(args.b) if n.endswith(".h5")) != names:
        diffs.append("the directories hold different file names")
    pairs = [(os.path.join(args.a, n), os.path.join(args.b, n), n + ":") for n in names]
else:
    pairs = [(args.a, args.b, "")]
for a, b, tag in pairs:
    if diffs and len(diffs) > 20:
        break
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        walk(tag + "/", fa, fb)
if len(pairs) > 1:
    print(f"{len(pairs)} file pairs")
print(f"compared {counts['groups']} groups, {counts['datasets']} datasets, {counts['attributes']} attributes "
      f"(excluding {', '.join(sorted(skip))}): {'equal' if not diffs else f'{len(diffs)} differences'}")
for d in diffs[:20]:
    print("  differs:", d)
sys.exit(1 if diffs else 0)
