# Shared by the CLI test scripts: a scratch directory, ok/bad reporting,
# and a small sweep base scene.
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
fail=0
ok()  { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fail=1; }
# write_base FILE: 150 bubbles, the paper's terms, a 30 tau run with
# centreline and jam analyses.
write_base() {
  cat > "$1" <<'JSON'
{"geometry": {"N": 150, "aspect": 3}, "forces": {"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {},
 "viscous_extended": {}, "drive": {"F_d": 0.1}}, "run": {"transient": 5, "measure": 25},
 "output": {"frames_every": 1000}, "analysis": {"centreline": {}, "jam": {}}}
JSON
}
