#!/bin/bash
# A/B of two builds' matcher benchmarks in turns, for this VM whose speed drifts by 15–30 % within
# minutes (docs/performance.md): each round runs the old build's benchmarks, then the new one's,
# each row the median of 3 interleaved repetitions. Compare the two builds round by round.
#
#   scripts/ab-bench.sh OLD_BUILD_DIR NEW_BUILD_DIR [ROUNDS=3]
#
# An old build: git worktree add /tmp/old COMMIT && cmake -S /tmp/old -B /tmp/old/build -G Ninja
# -DCMAKE_BUILD_TYPE=Release && ninja -C /tmp/old/build stereo_bench pipeline_bench
set -euo pipefail
if [[ $# -lt 2 ]]; then
  echo "usage: $0 OLD_BUILD_DIR NEW_BUILD_DIR [ROUNDS]" >&2
  exit 2
fi
rounds=${3:-3}
for r in $(seq 1 "$rounds"); do
  for b in "$1" "$2"; do
    echo "== $b, round $r"
    "$b/bin/stereo_bench" --benchmark_filter='sgm/640x480/D127|opencv_sgbm/640x480/D128$' \
      --benchmark_min_time=1 --benchmark_repetitions=3 --benchmark_enable_random_interleaving=true \
      --benchmark_report_aggregates_only=true 2>&1 | grep median
    "$b/bin/pipeline_bench" --benchmark_filter='PipelineKitti/sgm/2' --benchmark_min_time=1 \
      --benchmark_repetitions=3 --benchmark_report_aggregates_only=true 2>&1 | grep median
  done
done
