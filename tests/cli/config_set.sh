#!/usr/bin/env bash
# config_set.sh STEREOMAP DATA_DIR OUT_DIR: `--set KEY=VALUE` is a key of the config file (issue
# 19). `stereomap config` shows the settings --preset and --set give, and that output read back
# with --config gives the same settings; `run --set` maps as a config file with those keys does,
# byte for byte.
set -euo pipefail
stereomap=$1
data=$2
out=$3
rm -rf "$out" && mkdir -p "$out"
"$stereomap" config --preset thesis-corridor --set matcher.max_disparity=32 \
  --set floor.mode=floor --set overlay.enabled=true >"$out/shown.json"
grep -q '"max_disparity": 32' "$out/shown.json" || { echo "no D = 32: $(cat "$out/shown.json")"; exit 1; }
grep -q '"preset": "thesis-corridor"' "$out/shown.json" || { echo "not the preset"; exit 1; }
if grep -q '"mount"' "$out/shown.json"; then echo "a mount the config does not set"; exit 1; fi
"$stereomap" config --config "$out/shown.json" >"$out/again.json"
cmp "$out/shown.json" "$out/again.json" || { echo "config output does not read back"; exit 1; }
# The same keys as --set and in a file: the same map.
pair=("$data/aloeL.jpg" "$data/aloeR.jpg")
# (A pair has no mount height, so floor removal is off throughout.)
printf 'camera: {fx: 400, cx: 213, cy: 185, baseline_mm: 160}\nfloor: {mode: off}\n' >"$out/camera.yaml"
printf 'camera: {fx: 400, cx: 213, cy: 185, baseline_mm: 160}\nfloor: {mode: off}\nmatcher: {sgm: {p2: 900}}\nhss: 3\n' \
  >"$out/file.yaml"
"$stereomap" run "${pair[@]}" -q -o "$out/file" --config "$out/file.yaml"
"$stereomap" run "${pair[@]}" -q -o "$out/set" --config "$out/camera.yaml" \
  --set matcher.sgm.p2=900 --set hss=3
cmp "$out/file/map.cd" "$out/set/map.cd" || { echo "--set and the file map differently"; exit 1; }
"$stereomap" run "${pair[@]}" -q -o "$out/plain" --config "$out/camera.yaml"
if cmp -s "$out/file/map.cd" "$out/plain/map.cd"; then echo "--set changed nothing"; exit 1; fi
echo ok
