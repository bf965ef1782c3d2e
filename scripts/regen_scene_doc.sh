#!/usr/bin/env bash
# Regenerate docs/scene.md's field table (between its markers) from the
# field registry: `foamjam fields` prints it.
set -euo pipefail
cd "$(dirname "$0")/.."
FJ=${1:-build/foamjam}
/usr/bin/python3 - "$FJ" <<'PY'
import subprocess, sys
t = subprocess.run([sys.argv[1], "fields"], check=True, capture_output=True, text=True).stdout
doc = open("docs/scene.md").read()
b, e = "<!-- fields:begin -->\n", "<!-- fields:end -->"
i, j = doc.index(b) + len(b), doc.index(e)
open("docs/scene.md", "w").write(doc[:i] + t + doc[j:])
PY
