#!/usr/bin/env bash
# disparity_calib.sh STEREOMAP DATA_DIR OUT_DIR CALIB: `stereomap disparity --calib` on the raw
# opencv-doc pair left01/right01 with CALIB (a raw calibration made by `stereomap calibrate` on
# the opencv-doc pairs, see tests/CMakeLists.txt).
#  - it succeeds and says it rectified;
#  - its output is byte for byte what `stereomap rectify` followed by `stereomap disparity` on the
#    rectified pair gives (the pair really was rectified with that calibration, before matching);
#  - it differs from matching the raw pair (the rectification did something);
#  - a `rectified: true` calibration of the same size only checks sizes: the output is the same
#    as without --calib.
set -euo pipefail
stereomap=$1
data=$2
out=$3/disparity_calib
calib=$4
rm -rf "$out"
mkdir -p "$out"
left=$data/left01.jpg
right=$data/right01.jpg

report=$("$stereomap" disparity "$left" "$right" --calib "$calib" -o "$out/calib.png")
echo "$report"
grep -q "^rectified with $calib: rectified rig f " <<<"$report" ||
  { echo "no 'rectified with' line"; exit 1; }
# PNG IHDR: 640x480, 16-bit gray.
read -r -a ihdr <<<"$(od -An -tu1 -j16 -N10 "$out/calib.png")"
width=$(( (ihdr[0] << 24) | (ihdr[1] << 16) | (ihdr[2] << 8) | ihdr[3] ))
height=$(( (ihdr[4] << 24) | (ihdr[5] << 16) | (ihdr[6] << 8) | ihdr[7] ))
[[ $width -eq 640 && $height -eq 480 && ${ihdr[8]} -eq 16 && ${ihdr[9]} -eq 0 ]] ||
  { echo "IHDR ${ihdr[*]}: expected a 640x480 16-bit gray PNG"; exit 1; }

"$stereomap" rectify "$left" "$right" --calib "$calib" -o "$out/rect" >/dev/null
"$stereomap" disparity "$out/rect/left.png" "$out/rect/right.png" -o "$out/two_steps.png" \
  >/dev/null
cmp "$out/calib.png" "$out/two_steps.png" ||
  { echo "--calib differs from rectify + disparity"; exit 1; }

"$stereomap" disparity "$left" "$right" -o "$out/raw.png" >/dev/null
if cmp -s "$out/calib.png" "$out/raw.png"; then
  echo "--calib gave the same disparity as the raw pair: nothing was rectified"
  exit 1
fi

cat >"$out/rectified.yaml" <<'YAML'
image_width: 640
image_height: 480
rectified: true
fx: 515
fy: 515
cx: 319.5
cy: 239.5
baseline_mm: 83
YAML
report=$("$stereomap" disparity "$left" "$right" --calib "$out/rectified.yaml" \
  -o "$out/passed.png")
grep -q "^calibration (rectified: true) $out/rectified.yaml" <<<"$report" ||
  { echo "no pass-through line in: $report"; exit 1; }
cmp "$out/passed.png" "$out/raw.png" ||
  { echo "a rectified: true calibration changed the disparity"; exit 1; }
echo "ok"
