#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/, clang with ASan+UBSan) in build-fuzz/ and runs each over
# its seed corpus for a while; fails on any finding (crash, sanitizer report, leak, an input
# slower than 1 s, an allocation over 256 MB, or a process past 512 MB).
#   scripts/fuzz.sh                     every harness, 15 s each
#   scripts/fuzz.sh --seconds 600 kitti one harness, 10 minutes
#   scripts/fuzz.sh --seconds 0         replay the seed corpus through every harness (CI)
# New inputs go to build-fuzz/corpus/<harness>/ (fuzz/corpus/ holds the seeds and is only
# read); findings to build-fuzz/findings/<harness>/. See fuzz/README.md.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=15
harnesses=()
while (($#)); do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
if ((${#harnesses[@]} == 0)); then
  mapfile -t harnesses < <(sed -n '/^set(stereomap_fuzzers/,/)/p' fuzz/CMakeLists.txt |
    tr ' ()' '\n\n\n' | grep -v -e '^$' -e '^set$' -e '^stereomap_fuzzers$')
fi

scripts/setup.sh --deps-only
# Debian 12's clang 14 keeps libFuzzer's runtime in libclang-rt-14-dev (not pulled by clang).
source scripts/apt.sh
install_missing fuzz clang-14 libclang-rt-14-dev

build_dir=build-fuzz
if [[ ! -f "$build_dir/build.ninja" ]]; then
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTEREOMAP_FUZZ=ON -DSTEREOMAP_BUILD_TESTS=OFF \
    -DSTEREOMAP_BUILD_BENCHMARKS=OFF >/dev/null
fi
cmake --build "$build_dir" --target stereomap_fuzzers -j "$(nproc)"

# Leaks are findings too. ASan's quarantine of freed memory (256 MB by default) would by itself
# take a harness past 256 MB of RSS; 32 MB still catches use after free. Issue 16's limit is on
# allocations (-malloc_limit_mb=256); the process's RSS (ASan, libFuzzer's tables, OpenCV and
# yaml-cpp loaded) reaches 260 MB after a minute on the empty input, so its limit is 512 MB.
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0:quarantine_size_mb=32
export LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=()
for h in "${harnesses[@]}"; do
  bin="$build_dir/bin/${h}_fuzzer"
  [[ -x "$bin" ]] || { echo "fuzz: no harness $h ($bin)" >&2; exit 2; }
  work="$build_dir/corpus/$h" findings="$build_dir/findings/$h"
  mkdir -p "$work" "$findings"
  log="$build_dir/fuzz-$h.log"
  # --seconds 0: replay the seed corpus (findings included) once, no mutation: deterministic.
  if ((seconds > 0)); then length=(-max_total_time="$seconds"); else length=(-runs=0); fi
  if "$bin" "$work" "fuzz/corpus/$h" "${length[@]}" -rss_limit_mb=512 \
      -malloc_limit_mb=256 -timeout=1 -print_final_stats=1 -artifact_prefix="$findings/" \
      >"$log" 2>&1; then
    status=ok
  else
    status=FAILED
    failed+=("$h")
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -1)
  printf 'fuzz: %-12s %-6s %10s runs %7s exec/s  %s\n' "$h" "$status" "${runs:-?}" "${rate:-?}" \
    "${cov:-}"
done
if ((${#failed[@]})); then
  echo "fuzz: findings in ${failed[*]}: see $build_dir/fuzz-<harness>.log and $build_dir/findings/" >&2
  exit 1
fi
