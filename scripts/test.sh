#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test through ctest.
#   scripts/test.sh              Release build: unit, end-to-end and browser tests (installs
#                                chromium and tests/browser's npm packages when missing)
#   scripts/test.sh --sanitize   ASan+UBSan build: unit, command-line and end-to-end tests, and
#                                a short, fixed-seed run of every fuzz harness (label fuzz)
set -euo pipefail
cd "$(dirname "$0")/.."
# Test-only packages, installed here, not by setup.sh: the fleet tests (tests/fleet, both builds)
# start a Mosquitto broker of their own (setup.sh installs only its client library), and the
# unit tests read opencv-doc's real images (Middlebury's Aloe pair, 13 chessboard pairs); the
# man page and completion test formats the page with groff and parses the zsh script with zsh.
source scripts/apt.sh
install_missing test mosquitto openssl opencv-doc groff-base zsh
if [[ "${1:-}" == "--sanitize" ]]; then
  scripts/setup.sh --sanitize
  # unit and cli: the unit, command-line and end-to-end tests; fuzz: every fuzz harness over its
  # seed corpus (every past finding) and 10 000 mutants of it from a fixed seed, built with GCC
  # (fuzz/replay_main.cpp): deterministic, so a red run is a regression, not a random find. The
  # coverage-guided runs need clang's libFuzzer and are long jobs: scripts/fuzz.sh.
  # Left out to keep CI within its budget (docs/reliability.md#what-ci-runs): the fleet's
  # end-to-end tests (a broker, robots and a master per test; 116 s here, clean under the
  # sanitizers when they were written; the fleet's unit tests do run) and the demo (120 s here;
  # the `run` path it covers is the RunE2E tests', which run).
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp \
    ctest --test-dir build-sanitize -L '^(unit|cli|fuzz)$' -LE '^fleet_e2e$' \
      -E '^cli\.demo_maps_the_corridor$' --output-on-failure -j "$(nproc)"
else
  scripts/setup.sh
  # The browser tests (tests/browser, ctest label `browser`) need Debian's Chromium, Node.js
  # (Debian 12's 18.20 will do) with npm, and the npm package playwright-core; they are
  # test-only, so they are installed here, not in setup.sh. Node and npm go by their commands,
  # not by package name: a Node.js installed otherwise (NodeSource, nvm) is used as it is.
  install_missing test chromium
  command -v node >/dev/null 2>&1 || install_missing test nodejs
  command -v npm >/dev/null 2>&1 || install_missing test npm
  # The live ROS node's tests (tests/ros/live_node_test.cpp; the sanitizer build has no ROS
  # parts) start a ROS master (python3-rosmaster) and play and record bags (python3-rosbag).
  install_missing test python3-rosmaster python3-rosbag
  if [[ ! -d tests/browser/node_modules ]]; then
    (cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
  fi
  # A build configured before node was installed has no browser tests registered: look again.
  grep -q '^STEREOMAP_NODE:FILEPATH=/' build/CMakeCache.txt || cmake build >/dev/null
  ctest --test-dir build --output-on-failure -j "$(nproc)"
fi
