#!/usr/bin/env bash
# Soak: `stereomap run` over N frames made by looping a data set (frame k is frame k mod M of
# it, with its pose; images are symbolic links, so the looped set costs no disk), sampling the
# process's resident memory every few seconds. Prints the figures docs/reliability.md keeps.
#   scripts/soak.sh DATASET [FRAMES] [WORKDIR]     default 100000 frames, WORKDIR build/soak
#   SOAK_CONFIG=FILE scripts/soak.sh …              the run with --config FILE
#   SOAK_BIN=FILE scripts/soak.sh …                 another stereomap binary (default build/bin/)
# The run uses the default preset; the output (map.cd of every frame, checkpoints) is kept in
# WORKDIR/out, the memory samples in WORKDIR/rss.csv (seconds, bytes of map.cd, RSS in KiB).
set -euo pipefail
cd "$(dirname "$0")/.."
dataset=$(realpath "${1:?usage: scripts/soak.sh DATASET [FRAMES] [WORKDIR]}")
frames=${2:-100000}
work=${3:-build/soak}
bin=${SOAK_BIN:-build/bin/stereomap}
[[ -x $bin ]] || { echo "soak: $bin is missing: run scripts/setup.sh first" >&2; exit 2; }
[[ -f $dataset/poses.csv ]] || { echo "soak: $dataset/poses.csv: no such file" >&2; exit 2; }

rm -rf "$work"
mkdir -p "$work/data/left" "$work/data/right"
cp "$dataset/calib.yaml" "$work/data/"
# The looped poses: frame k takes the pose of frame k mod M and the time k / 10 s.
python3 - "$dataset" "$work/data" "$frames" <<'EOF'
import csv, os, sys
src, dst, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
with open(os.path.join(src, "poses.csv")) as f:
    rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
header, poses = rows[0], rows[1:]
with open(os.path.join(dst, "poses.csv"), "w") as out:
    out.write(",".join(header) + "\n")
    for k in range(n):
        p = poses[k % len(poses)]
        out.write(",".join([str(k), "%.4f" % (k / 10)] + p[2:]) + "\n")
        for side in ("left", "right"):
            os.symlink(os.path.join(src, side, "%06d.png" % int(p[0])),
                       os.path.join(dst, side, "%06d.png" % k))
EOF

start=$(date +%s.%N)
"$bin" run "$work/data" -o "$work/out" -q ${SOAK_CONFIG:+--config "$SOAK_CONFIG"} &
pid=$!
echo "seconds,map_cd_bytes,rss_kib" >"$work/rss.csv"
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  cd_bytes=$(stat -c %s "$work/out/map.cd" 2>/dev/null || echo 0)
  now=$(date +%s.%N)
  [[ -n $rss ]] && echo "$(echo "$now - $start" | bc),$cd_bytes,$rss" >>"$work/rss.csv"
  sleep 5
done
wait "$pid"
end=$(date +%s.%N)
written=$(python3 -c "import json;print(json.load(open('$work/out/summary.json'))['frames'])" 2>/dev/null || echo "?")
python3 - "$work/rss.csv" "$frames" "$(echo "$end - $start" | bc)" "$written" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
n, secs, mapped = int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
rss = [int(r["rss_kib"]) for r in rows]
tenth = rss[len(rss) // 10] if rss else 0
print(f"soak: {n} frames ({mapped} mapped) in {secs:.0f} s, {n / secs:.1f} frames/s")
if rss:
    print(f"soak: RSS at 10 % of the run {tenth / 1024:.1f} MiB, at the end {rss[-1] / 1024:.1f} MiB, "
          f"peak {max(rss) / 1024:.1f} MiB ({len(rss)} samples); growth after the first tenth "
          f"{(max(rss[len(rss) // 10:]) - tenth) / 1024:.1f} MiB")
EOF
