#!/usr/bin/env bash
# Installs what stereomap needs (Debian packages, only those missing) and builds it.
#   scripts/setup.sh            Release build in build/
#   scripts/setup.sh --sanitize ASan+UBSan build in build-sanitize/
#   scripts/setup.sh --deps-only the packages only, no build (scripts/fuzz.sh builds its own)
# Idempotent: with everything installed and built it finishes in seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
cmake_args=(-DCMAKE_BUILD_TYPE=Release)
if [[ "${1:-}" == "--sanitize" ]]; then
  build_dir=build-sanitize
  # -O1 and line tables only (-g1): what ASan's documentation advises, enough for symbolized
  # stack traces, and half the compile time of RelWithDebInfo's -O2 -g (measured on four of the
  # slowest files: 57 → 28 s, 13 → 8 s, 30 → 14 s, 64 → 31 s), which CI's budget needs.
  cmake_args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
    -DSTEREOMAP_SANITIZE=ON -DSTEREOMAP_BUILD_BENCHMARKS=OFF)
fi
[[ -n "${CI:-}" ]] && cmake_args+=(-DSTEREOMAP_WERROR=ON)

# Why each package is here: docs/dependencies.md.
# OpenCV: only the five modules' -dev packages (libopencv-dev would pull every module, VTK and
# more; cmake/StereomapOpenCV.cmake finds the modules without its CMake package).
packages=(build-essential cmake ninja-build pkg-config libopencv-core-dev libopencv-imgproc-dev
  libopencv-imgcodecs-dev libopencv-calib3d-dev libopencv-videoio-dev libgtest-dev
  libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libyaml-cpp-dev
  libcpp-httplib-dev libmosquitto-dev)
# The ROS 1 parts (docs/ros.md): bags through rosbag_storage and the messages they carry, the
# live node through roscpp and message_filters. The
# sanitizer build leaves them out (CMakeLists.txt, STEREOMAP_ROS), so it does not install them.
if [[ "${1:-}" != "--sanitize" ]]; then
  packages+=(librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev
    libstd-msgs-dev libtf2-msgs-dev libvisualization-msgs-dev libmap-msgs-dev libroscpp-dev
    libmessage-filters-dev)
fi
source scripts/apt.sh
install_missing setup "${packages[@]}"

[[ "${1:-}" == "--deps-only" ]] && exit 0

if [[ ! -f "$build_dir/build.ninja" ]]; then
  cmake -S . -B "$build_dir" -G Ninja "${cmake_args[@]}" >/dev/null
else
  cmake "$build_dir" "${cmake_args[@]}" >/dev/null
fi
cmake --build "$build_dir" -j "$(nproc)"
