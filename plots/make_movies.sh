#!/usr/bin/env bash
# Movies of the bubbles (coloured by speed) and of the contact network for
# one stick-slip run (F_d = 0.5) and one steady run (F_d = 0.9), alpha = 1,
# at the paper's size: runs sweeps/scenes/paper_movie.json at the two drives
# (frames every 0.2 tau over 40 tau), renders with plots/movie.py and
# assembles out/movies/{stick_slip,steady}.mp4 with Debian's ffmpeg
# (installed if missing).
#   bash plots/make_movies.sh [N]     # N mobile bubbles (default: the scene's 1000)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/foamjam ] || bash scripts/setup.sh
if ! command -v ffmpeg >/dev/null; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends ffmpeg >/dev/null
fi
mkdir -p out/movies
for pair in "stick_slip 0.5" "steady 0.9"; do
  set -- $pair
  name=$1; fd=$2
  /usr/bin/python3 - sweeps/scenes/paper_movie.json "out/movies/$name.json" "$fd" "${N:-}" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["forces"]["drive"]["F_d"] = float(sys.argv[3])
if sys.argv[4]:
    s["geometry"]["N"] = int(sys.argv[4])
json.dump(s, open(sys.argv[2], "w"))
PY
  build/foamjam run "out/movies/$name.json" -o "out/movies/$name.h5" --force -q
  rm -rf "out/movies/${name}_frames"
  /usr/bin/python3 plots/movie.py "out/movies/$name.h5" "out/movies/${name}_frames" --from 100
  ffmpeg -loglevel error -y -framerate 20 -i "out/movies/${name}_frames/frame_%05d.png" \
    -vf "pad=ceil(iw/2)*2:ceil(ih/2)*2" -c:v libx264 -pix_fmt yuv420p "out/movies/$name.mp4"
  echo "wrote out/movies/$name.mp4"
done
