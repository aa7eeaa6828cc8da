#!/usr/bin/env bash
# disparity_png.sh STEREOMAP DATA_DIR OUT_DIR: `stereomap disparity` on the Aloe pair at a
# quarter size writes a 16-bit gray PNG of the right size, and eval-disparity reads it back.
set -euo pipefail
stereomap=$1
data=$2
out=$3
mkdir -p "$out"
rm -f "$out/aloe.png" "$out/aloe_view.png"
"$stereomap" disparity "$data/aloeL.jpg" "$data/aloeR.jpg" --scale 1/4 --max-disparity 56 \
  -o "$out/aloe.png" --display "$out/aloe_view.png"
# PNG signature, then IHDR: width and height (4 bytes each, big-endian), bit depth, colour type.
read -r -a sig <<<"$(od -An -tu1 -N8 "$out/aloe.png")"
[[ "${sig[*]}" == "137 80 78 71 13 10 26 10" ]] || { echo "not a PNG"; exit 1; }
read -r -a ihdr <<<"$(od -An -tu1 -j16 -N10 "$out/aloe.png")"
width=$(( (ihdr[0] << 24) | (ihdr[1] << 16) | (ihdr[2] << 8) | ihdr[3] ))
height=$(( (ihdr[4] << 24) | (ihdr[5] << 16) | (ihdr[6] << 8) | ihdr[7] ))
[[ $width -eq 320 && $height -eq 278 ]] || { echo "size ${width}x$height, expected 320x278"; exit 1; }
[[ ${ihdr[8]} -eq 16 ]] || { echo "bit depth ${ihdr[8]}, expected 16"; exit 1; }
[[ ${ihdr[9]} -eq 0 ]] || { echo "colour type ${ihdr[9]}, expected 0 (gray)"; exit 1; }
read -r -a view <<<"$(od -An -tu1 -j24 -N2 "$out/aloe_view.png")"
[[ ${view[0]} -eq 8 ]] || { echo "view bit depth ${view[0]}, expected 8"; exit 1; }
# Read back as disparities (value / 256) and evaluated: the figures must be sane.
json=$("$stereomap" eval-disparity "$out/aloe.png" --gt "$data/aloeGT.png" --gt-scale 4 --json)
density=$(grep -o '"density_percent": [0-9.]*' <<<"$json" | grep -o '[0-9.]*$')
echo "density $density %"
awk -v d="$density" 'BEGIN { exit !(d > 80 && d <= 100) }'
