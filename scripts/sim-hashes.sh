#!/usr/bin/env bash
# Renders six simulated data sets with one stereomap binary and prints the MD5 of every file
# they hold, sorted: a change that must not move a rendered byte is checked by running this with
# the binaries from before and after it and comparing the two lists (docs/performance.md,
# "Simulator"). The sets cover both render paths and the built-in scenes: the whole corridor with
# the camera left and forward, 80 frames of the lobby and the classroom, 40 frames of a tilted
# camera (the per-sample path) and 40 at 640 x 480 with 3 x 3 rays per pixel.
#   scripts/sim-hashes.sh BINARY OUTDIR > hashes.txt
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: scripts/sim-hashes.sh BINARY OUTDIR" >&2
  exit 2
fi
bin=$1
out=$2
mkdir -p "$out"
sim() { "$bin" simulate --force --output "$out/$1" "${@:2}" >/dev/null; }
sim corridor --scene corridor
sim corridor-fwd --scene corridor --mount-yaw-deg 0
sim lobby --scene lobby --frames 80
sim classroom --scene classroom --frames 80
sim corridor-tilt --scene corridor --frames 40 --tilt-deg -5
sim corridor-big --scene corridor --frames 40 --width 640 --height 480 --supersample 3
(cd "$out" && find . -type f | LC_ALL=C sort | xargs md5sum)
