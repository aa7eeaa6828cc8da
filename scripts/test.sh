#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test through ctest.
#   scripts/test.sh              Release build: unit, end-to-end and browser tests (installs
#                                chromium and tests/browser's npm packages when missing)
#   scripts/test.sh --sanitize   ASan+UBSan build: unit, command-line and end-to-end tests, then
#                                a short run of every fuzz harness (scripts/fuzz.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
# The fleet tests (tests/fleet, both builds) start a Mosquitto broker of their own: test-only,
# so the broker is installed here, not by setup.sh (which installs its client library).
source scripts/apt.sh
install_missing test mosquitto openssl
if [[ "${1:-}" == "--sanitize" ]]; then
  scripts/setup.sh --sanitize
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp \
    ctest --test-dir build-sanitize -L '^(unit|cli)$' -LE '^fleet_e2e$' --output-on-failure \
      -j "$(nproc)"
  # The fleet's end-to-end tests (a broker, robots and a master per test) are left out here to
  # keep CI under its budget: 116 s under the sanitizers, and they passed them clean when they
  # were written (docs/reliability.md); the fleet's unit tests do run here.
  # Fuzzing belongs with the sanitizer run: its harnesses are ASan+UBSan builds too. CI replays
  # the seed corpus, every past finding included, through every harness: deterministic, so a red
  # run is a regression, not a new random find; the mutating runs are long jobs
  # (STEREOMAP_FUZZ_SECONDS=N, docs/reliability.md has the figures).
  scripts/fuzz.sh --seconds "${STEREOMAP_FUZZ_SECONDS:-0}"
else
  scripts/setup.sh
  # The browser tests (tests/browser, ctest label `browser`) need Debian's Chromium and the npm
  # package playwright-core; they are test-only, so they are installed here, not in setup.sh.
  install_missing test chromium
  if [[ ! -d tests/browser/node_modules ]]; then
    if ! command -v npm >/dev/null 2>&1; then
      echo "test: npm is missing: the browser tests need Node.js 20 and npm" >&2
      exit 2
    fi
    (cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
  fi
  ctest --test-dir build --output-on-failure -j "$(nproc)"
fi
