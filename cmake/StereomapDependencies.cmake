# The libraries stereomap's library modules link, as targets: included by the top CMakeLists.txt
# and, installed beside it, by stereomapConfig.cmake, so that a project using
# find_package(stereomap) gets the same targets (docs/dependencies.md says why each is here).
include(${CMAKE_CURRENT_LIST_DIR}/StereomapOpenCV.cmake)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# cpp-httplib for the viewer. Upstream installs a CMake package with httplib::httplib; Debian 12's
# libcpp-httplib-dev ships only a pkg-config file (a compiled library whose flags, e.g.
# CPPHTTPLIB_OPENSSL_SUPPORT, must match), so fall back to that under the same target name.
if(NOT TARGET httplib::httplib)
  find_package(httplib QUIET)
endif()
if(NOT TARGET httplib::httplib)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(cpp_httplib REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
  add_library(httplib::httplib ALIAS PkgConfig::cpp_httplib)
endif()
