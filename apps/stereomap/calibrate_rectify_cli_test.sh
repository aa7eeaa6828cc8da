#!/usr/bin/env bash
# End-to-end checks of `stereomap calibrate` and `stereomap rectify` on the opencv-doc
# chessboard pairs: the happy path, and that each bad input gives one line on stderr naming the
# file or option, exit code 2, and leaves an existing output untouched.
#   calibrate_rectify_cli_test.sh BIN DATA_DIR
set -uo pipefail
bin=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# expect_error NEEDLE ARGS...: exit code 2 and one stderr line containing NEEDLE.
expect_error() {
  local needle=$1
  shift
  "$bin" "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  [[ $rc -eq 2 ]] || fail "exit $rc, not 2: $*"
  [[ $(wc -l <"$tmp/err") -eq 1 ]] || fail "stderr is not one line: $* -> $(cat "$tmp/err")"
  grep -qF -- "$needle" "$tmp/err" || fail "stderr lacks '$needle': $* -> $(cat "$tmp/err")"
}

left="$data/left[0-9]*.jpg"
right="$data/right[0-9]*.jpg"
calib=$tmp/calib.yaml

# Happy path: 13 pairs calibrate; the report and the file are there.
if "$bin" calibrate --left "$left" --right "$right" --board 9x6 --square 25 -o "$calib" \
    >"$tmp/report" 2>"$tmp/err"; then
  for line in "views: 13 used, 0 rejected" "RMS reprojection error:" "baseline: 83." \
      "rectified epipolar error: mean" "left08.jpg + right08.jpg"; do
    grep -qF "$line" "$tmp/report" || fail "calibrate report lacks '$line'"
  done
  grep -q "^rectified: false" "$calib" || fail "calib.yaml lacks 'rectified: false'"
  grep -q "^P2: " "$calib" || fail "calib.yaml lacks P2"
else
  fail "calibrate failed: $(cat "$tmp/err")"
fi

if "$bin" rectify "$data/left01.jpg" "$data/right01.jpg" --calib "$calib" -o "$tmp/rect" \
    --check >"$tmp/out" 2>"$tmp/err"; then
  for f in left.png right.png check.png; do
    [[ -s $tmp/rect/$f ]] || fail "rectify did not write $f"
  done
else
  fail "rectify failed: $(cat "$tmp/err")"
fi

# --camera-info: the same calibration as a ROS camera_info pair, which rectifies the pair to the
# same pixels as calib.yaml does.
if "$bin" calibrate --left "$left" --right "$right" --board 9x6 --square 25 -o "$tmp/ci.yaml" \
    --camera-info "$tmp/ros" >"$tmp/report" 2>"$tmp/err"; then
  grep -qF "wrote $tmp/ros/left.yaml and $tmp/ros/right.yaml (ROS camera_info)" "$tmp/report" ||
    fail "calibrate --camera-info does not report the pair"
  for f in left.yaml right.yaml; do
    grep -q "^distortion_model: plumb_bob" "$tmp/ros/$f" || fail "$f lacks distortion_model"
  done
  if "$bin" rectify "$data/left01.jpg" "$data/right01.jpg" --calib "$tmp/ros/left.yaml" \
      -o "$tmp/rect_ros" --check >"$tmp/out" 2>"$tmp/err"; then
    cmp -s "$tmp/rect/left.png" "$tmp/rect_ros/left.png" ||
      fail "camera_info rectifies the left image differently from calib.yaml"
    cmp -s "$tmp/rect/right.png" "$tmp/rect_ros/right.png" ||
      fail "camera_info rectifies the right image differently from calib.yaml"
  else
    fail "rectify --calib left.yaml failed: $(cat "$tmp/err")"
  fi
  expect_error "right.yaml: a ROS camera_info file whose name has no 'left'" \
    rectify "$data/left01.jpg" "$data/right01.jpg" --calib "$tmp/ros/right.yaml" -o "$tmp/rect"
else
  fail "calibrate --camera-info failed: $(cat "$tmp/err")"
fi

# Bad options and inputs.
expect_error "--board: board size '9x'" calibrate --left "$left" --right "$right" --board 9x \
  --square 25 -o "$tmp/x.yaml"
expect_error "--board: board size '9by6'" calibrate --left "$left" --right "$right" \
  --board 9by6 --square 25 -o "$tmp/x.yaml"
expect_error "columns and rows must differ" calibrate --left "$left" --right "$right" \
  --board 6x6 --square 25 -o "$tmp/x.yaml"
expect_error "--square: 0: must be in (0, 10000] mm" calibrate --left "$left" --right "$right" \
  --board 9x6 --square 0 -o "$tmp/x.yaml"
expect_error "--alpha" calibrate --left "$left" --right "$right" --board 9x6 --square 25 \
  --alpha 1.5 -o "$tmp/x.yaml"
expect_error "--left '$data/none*.jpg': no file matches" calibrate --left "$data/none*.jpg" \
  --right "$right" --board 9x6 --square 25 -o "$tmp/x.yaml"
expect_error "--left matches 9 files, --right 13" calibrate --left "$data/left0*.jpg" \
  --right "$right" --board 9x6 --square 25 -o "$tmp/x.yaml"
expect_error "all images must have one size" calibrate --left "$data/left*.jpg" \
  --right "$data/right*.jpg" --board 9x6 --square 25 -o "$tmp/x.yaml"

# Too few views: an error, and the calibration already there is kept.
cp "$calib" "$tmp/before.yaml"
expect_error "4 usable views of 4, need at least 5" calibrate --left "$data/left0[1-4].jpg" \
  --right "$data/right0[1-4].jpg" --board 9x6 --square 25 -o "$calib"
cmp -s "$calib" "$tmp/before.yaml" || fail "a failed calibrate changed $calib"

# A lens model that bends wildly beyond the board's corners: refused, not written.
expect_error "rectification is degenerate" calibrate --left "$left" --right "$right" \
  --board 9x6 --square 25 --distortion rational8 --corner-window 8 -o "$tmp/x.yaml"
[[ -e $tmp/x.yaml ]] && fail "a refused calibration was written"

# A board that is not in the images: every view is rejected, by name.
expect_error "left01.jpg + right01.jpg (board not found in either image)" calibrate \
  --left "$left" --right "$right" --board 8x5 --square 25 -o "$tmp/x.yaml"

expect_error \
  "aloeL.jpg (calibration $calib): left image is 1282x1110, the calibration is for 640x480" \
  rectify "$data/aloeL.jpg" "$data/right01.jpg" --calib "$calib" -o "$tmp/rect"
expect_error "aloeR.jpg (calibration $calib): right image is 1282x1110" \
  rectify "$data/left01.jpg" "$data/aloeR.jpg" --calib "$calib" -o "$tmp/rect"
expect_error "missing.jpg" rectify "$data/left01.jpg" "$data/missing.jpg" --calib "$calib" \
  -o "$tmp/rect"
expect_error "$tmp/none.yaml: cannot open" rectify "$data/left01.jpg" "$data/right01.jpg" \
  --calib "$tmp/none.yaml" -o "$tmp/rect"
sed 's/^R1: \[.*\]$/R1: [1, 0, 0, 0, 1, 0, 0, 0, 2]/' "$calib" >"$tmp/edited.yaml"
expect_error "edited.yaml: R1: not a rotation matrix" rectify "$data/left01.jpg" \
  "$data/right01.jpg" --calib "$tmp/edited.yaml" -o "$tmp/rect"
grep -v "^P2: " "$calib" >"$tmp/nop2.yaml"
expect_error "nop2.yaml: P2: missing" rectify "$data/left01.jpg" "$data/right01.jpg" \
  --calib "$tmp/nop2.yaml" -o "$tmp/rect"

if ((failures)); then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all calibrate/rectify CLI checks passed"
