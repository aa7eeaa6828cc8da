#!/usr/bin/env bash
# preset_names.sh STEREOMAP DATA_DIR OUT_DIR: one preset vocabulary (issue 19). `disparity`
# takes the run presets' names; its old name `thesis` gives the same bytes as thesis-corridor,
# with one line on stderr naming the new name; `--preset default` matches as `run` does.
set -euo pipefail
stereomap=$1
data=$2
out=$3
mkdir -p "$out"
pair=("$data/aloeL.jpg" "$data/aloeR.jpg" --scale 1/4)
"$stereomap" disparity "${pair[@]}" --preset thesis-corridor -o "$out/now.png" 2>"$out/now.err"
"$stereomap" disparity "${pair[@]}" --preset thesis -o "$out/old.png" 2>"$out/old.err"
cmp "$out/now.png" "$out/old.png" || { echo "--preset thesis and thesis-corridor differ"; exit 1; }
[[ ! -s "$out/now.err" ]] || { echo "thesis-corridor printed: $(cat "$out/now.err")"; exit 1; }
expected="stereomap: --preset thesis is an old name (still accepted): use thesis-corridor, as every command does"
[[ "$(cat "$out/old.err")" == "$expected" ]] || { echo "stderr: $(cat "$out/old.err")"; exit 1; }
# default: the run's default matcher (sgm, D = 48, no fill), so not the thesis's bytes.
"$stereomap" disparity "${pair[@]}" --preset default -o "$out/default.png"
"$stereomap" disparity "${pair[@]}" --matcher sgm --max-disparity 48 --fill none -o "$out/sgm.png"
cmp "$out/default.png" "$out/sgm.png" || { echo "--preset default is not sgm D=48 without fill"; exit 1; }
# A config and a run preset together are refused, as `run` refuses a preset the config contradicts.
printf 'preset: default\n' >"$out/c.yaml"
if "$stereomap" disparity "${pair[@]}" --preset thesis-corridor --config "$out/c.yaml" \
    -o "$out/x.png" 2>"$out/both.err"; then
  echo "--preset with --config was accepted"; exit 1
fi
grep -q "give one or the other" "$out/both.err" || { echo "stderr: $(cat "$out/both.err")"; exit 1; }
echo ok
