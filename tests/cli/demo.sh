#!/usr/bin/env bash
# demo.sh STEREOMAP OUT_DIR: the README's main job, `stereomap demo`, run in a fresh folder: it
# exits 0, simulates the whole corridor and maps every frame into ./stereomap-demo/, and a second
# run in the same folder replaces the first.
set -euo pipefail
stereomap=$1
out=$2
rm -rf "$out"
mkdir -p "$out"
cd "$out"
for attempt in 1 2; do
  "$stereomap" demo > demo.log 2>&1 || { cat demo.log; echo "demo failed (run $attempt)"; exit 1; }
done
frames=$(ls stereomap-demo/data/left | wc -l)
[[ $frames -eq 584 ]] || { echo "$frames frames simulated, expected the corridor's 584"; exit 1; }
for f in map.cd map.pgm map.yaml detections.pgm sonar.pgm map.png summary.json gt/map.yaml; do
  [[ -s stereomap-demo/run/$f ]] || { echo "stereomap-demo/run/$f is missing or empty"; exit 1; }
done
mapped=$(grep -o '"frames": [0-9]*' stereomap-demo/run/summary.json | head -1 | grep -o '[0-9]*$')
[[ $mapped -eq 584 ]] || { echo "summary.json: $mapped frames mapped, expected 584"; exit 1; }
grep -q "look at:" demo.log || { cat demo.log; echo "demo did not say where to look"; exit 1; }
