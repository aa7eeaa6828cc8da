#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test through ctest.
#   scripts/test.sh              Release build: unit, end-to-end and browser tests
#   scripts/test.sh --sanitize   ASan+UBSan build: unit tests only
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "--sanitize" ]]; then
  scripts/setup.sh --sanitize
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-sanitize -L unit --output-on-failure -j "$(nproc)"
else
  scripts/setup.sh
  ctest --test-dir build --output-on-failure -j "$(nproc)"
fi
