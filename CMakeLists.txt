cmake_minimum_required(VERSION 3.25)
project(stereomap VERSION 0.1.0 LANGUAGES CXX)

# Options are prefixed so that stereomap can be added to a larger build without clashes.
option(STEREOMAP_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(STEREOMAP_BUILD_BENCHMARKS "Build the Google Benchmark binaries in bench/" ON)
option(STEREOMAP_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(STEREOMAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STEREOMAP_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only; with ASan+UBSan)" OFF)
# The ROS 1 parts (bag input and output, the live node; docs/ros.md) need Debian's ROS packages.
# AUTO builds them where those are found, except in the sanitizer and fuzz builds: Debian's ROS
# libraries are not instrumented, and those runs test our own code (docs/ros.md says more).
set(STEREOMAP_ROS AUTO CACHE STRING "Build the ROS 1 parts: AUTO, ON (fail without the packages) or OFF")
set_property(CACHE STEREOMAP_ROS PROPERTY STRINGS AUTO ON OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include(cmake/StereomapDependencies.cmake)
find_package(CLI11 REQUIRED)

# libmosquitto (Debian libmosquitto-dev) for the fleet: `run --publish`, `master`, `fleet-sim`.
# Optional: without it those parts are left out and everything else builds (docs/fleet.md).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(libmosquitto QUIET IMPORTED_TARGET GLOBAL libmosquitto)
endif()
if(TARGET PkgConfig::libmosquitto)
  message(STATUS "stereomap: MQTT fleet support with libmosquitto ${libmosquitto_VERSION}")
else()
  message(STATUS "stereomap: libmosquitto not found: no MQTT fleet support (run --publish, master)")
endif()

if(STEREOMAP_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "STEREOMAP_FUZZ needs clang (libFuzzer): configure with "
    "-DCMAKE_CXX_COMPILER=clang++; scripts/fuzz.sh does")
endif()
include(cmake/StereomapModule.cmake)

set(STEREOMAP_HAVE_ROS OFF)
if(STEREOMAP_ROS STREQUAL "ON" OR
   (STEREOMAP_ROS STREQUAL "AUTO" AND NOT STEREOMAP_SANITIZE AND NOT STEREOMAP_FUZZ))
  include(cmake/StereomapRos.cmake)
  if(STEREOMAP_ROS STREQUAL "ON" AND NOT STEREOMAP_HAVE_ROS)
    message(FATAL_ERROR "STEREOMAP_ROS=ON, but these are missing: ${STEREOMAP_ROS_MISSING} "
      "(scripts/setup.sh installs Debian's ROS packages)")
  endif()
endif()
message(STATUS "stereomap: ROS parts ${STEREOMAP_HAVE_ROS}")

if(STEREOMAP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()

# Library modules, in dependency order (see docs/architecture.md).
set(stereomap_modules core stereo vision mapping io sim pipeline viewer fleet)
if(STEREOMAP_HAVE_ROS)
  list(APPEND stereomap_modules ros)
endif()
foreach(module ${stereomap_modules})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/stereomap/${module}/CMakeLists.txt)
    add_subdirectory(stereomap/${module})
  endif()
endforeach()

add_subdirectory(apps/stereomap)

if(STEREOMAP_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()

if(STEREOMAP_FUZZ OR STEREOMAP_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()

if(STEREOMAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

include(cmake/StereomapInstall.cmake)
