#!/usr/bin/python3
"""The compile flags every engine file gets (compile_commands.json).

Determinism needs -ffp-contract=off and no fast-math in every file of the
library (docs/determinism.md). Speed needs -frounding-math in none but the
CGAL one: CGAL's CMake target adds it (its interval arithmetic needs it),
and in the other files it keeps the integrators' SIMD loops scalar and the
pair loop about 3x slower (BENCHMARKS.md, "The build fix").
Usage: test_build_flags.py BUILD_DIR SOURCE_DIR
"""
import json
import os
import sys

build, source = sys.argv[1], os.path.realpath(sys.argv[2])
with open(os.path.join(build, "compile_commands.json")) as f:
    commands = json.load(f)
cgal_only = os.path.join(source, "src", "analysis", "triangulation.cpp")
bad = []
seen = 0
for c in commands:
    path = os.path.realpath(c["file"])
    if not path.startswith(os.path.join(source, "src") + os.sep):
        continue
    seen += 1
    args = c.get("command", " ".join(c.get("arguments", []))).split()
    for flag in ("-ffp-contract=off", "-fno-fast-math"):
        if flag not in args:
            bad.append(f"{path}: {flag} missing")
    if "-ffast-math" in args:
        bad.append(f"{path}: -ffast-math given")
    if "-frounding-math" in args and path != cgal_only:
        bad.append(f"{path}: -frounding-math given (only {cgal_only} may have it)")
if seen < 10:
    bad.append(f"only {seen} files of src/ in compile_commands.json")
for b in bad:
    print(b)
print(f"{seen} files of src/ checked, {len(bad)} problems")
sys.exit(1 if bad else 0)
