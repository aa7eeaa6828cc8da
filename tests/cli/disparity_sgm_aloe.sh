#!/usr/bin/env bash
# disparity_sgm_aloe.sh STEREOMAP DATA_DIR OUT_DIR: the default matcher (sgm) on the Aloe pair at
# one-third size, D = 70, against its ground truth, beside OpenCV SGBM and SGBM followed by the
# row-wise background fill (docs/accuracy.md, "Matchers"). Measured: sgm bad-2 5.1 % (missing =
# bad), SGBM with its defaults 31.2 %, SGBM + fill 12.3 %; sgm must stay under 6.5 % and below
# both peers.
set -euo pipefail
stereomap=$1
data=$2
out=$3
mkdir -p "$out"
bad2() {
  "$stereomap" eval-disparity "$1" --gt "$data/aloeGT.png" --gt-scale 3 --json |
    tr -d '\n' | grep -o '"bad_2": *{[^}]*}' | grep -o '"with_missing_percent": *[0-9.]*' |
    grep -o '[0-9.]*$'
}
common=("$data/aloeL.jpg" "$data/aloeR.jpg" --scale 1/3 --max-disparity 70)
"$stereomap" disparity "${common[@]}" -o "$out/sgm.png" >/dev/null
"$stereomap" disparity "${common[@]}" --matcher opencv-sgbm -o "$out/sgbm.png" >/dev/null
"$stereomap" disparity "${common[@]}" --matcher opencv-sgbm --fill background \
  -o "$out/sgbm_fill.png" >/dev/null
sgm=$(bad2 "$out/sgm.png")
sgbm=$(bad2 "$out/sgbm.png")
fill=$(bad2 "$out/sgbm_fill.png")
echo "bad-2: sgm $sgm %, opencv-sgbm $sgbm %, opencv-sgbm + fill $fill %"
awk -v s="$sgm" -v a="$sgbm" -v b="$fill" 'BEGIN { exit !(s < 6.5 && s < a && s < b) }'
