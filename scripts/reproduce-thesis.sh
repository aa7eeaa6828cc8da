#!/usr/bin/env bash
# Reproduces the thesis's three experiments (ch. IV) on the built-in simulated scenes, with the
# thesis's settings and with our default preset, and evaluates every map against the ground
# truth and against the sonar baseline. Writes everything under ${OUT:-results/}; docs/results.md
# holds the table this produced, with the date and commit.
#   scripts/reproduce-thesis.sh            the whole paths (about 25 min of CPU on two cores)
#   FRAMES=200 scripts/reproduce-thesis.sh shorter runs for a quick look
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >/dev/null
sm=build/bin/stereomap
out=${OUT:-results}
frames=${FRAMES:-0}
mkdir -p "$out"

sim() {  # sim NAME SCENE [simulate options...]
  local name=$1 scene=$2; shift 2
  [[ -f "$out/data/$name/poses.csv" ]] || "$sm" simulate --scene "$scene" --frames "$frames" \
    -o "$out/data/$name" --force "$@"
}
map() {  # map DATA RUN PRESET
  "$sm" run "$out/data/$1" -o "$out/runs/$2" --preset "$3" -q
  "$sm" eval "$out/runs/$2" --gt "$out/data/$1" > "$out/runs/$2/eval.txt"
  "$sm" eval "$out/runs/$2" --gt "$out/data/$1" --json > "$out/runs/$2/eval.json"
}

# Experiment 1, the corridor: three runs with the camera facing left, forward and right (the
# thesis's poses 270, 0 and 90 count clockwise: our yaws 90, 0, 270), then their union.
for yaw in 90 0 270; do
  sim "corridor-yaw$yaw" corridor --mount-yaw-deg "$yaw"
  map "corridor-yaw$yaw" "corridor-yaw$yaw-thesis" thesis-corridor
  map "corridor-yaw$yaw" "corridor-yaw$yaw-default" default
done
for preset in thesis default; do
  "$sm" merge "$out/runs/corridor-yaw90-$preset" "$out/runs/corridor-yaw0-$preset" \
    "$out/runs/corridor-yaw270-$preset" -o "$out/runs/corridor-merged-$preset"
  # The union is scored against the forward run's ground truth (the same walls).
  "$sm" eval "$out/runs/corridor-merged-$preset" --gt "$out/data/corridor-yaw0" \
    > "$out/runs/corridor-merged-$preset/eval.txt"
  "$sm" eval "$out/runs/corridor-merged-$preset" --gt "$out/data/corridor-yaw0" --json \
    > "$out/runs/corridor-merged-$preset/eval.json"
done

# Experiment 2, the lobby in very dim light, camera forward.
sim lobby lobby
map lobby lobby-thesis thesis-lowlight
map lobby lobby-default default

# Experiment 3, the classroom, driven counter-clockwise, camera facing out: level and tilted 20°.
sim classroom-level classroom --tilt-deg 0
sim classroom-tilt20 classroom --tilt-deg 20
for t in level tilt20; do
  map "classroom-$t" "classroom-$t-thesis" thesis-open-area
  map "classroom-$t" "classroom-$t-default" default
done

echo "results in $out/runs/*/eval.txt, maps in $out/runs/*/map.png"
