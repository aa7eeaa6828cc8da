# Shared build settings for stereomap's own targets only (never for imported ones).
include(GNUInstallDirs)
add_library(stereomap_flags INTERFACE)
target_compile_options(stereomap_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(STEREOMAP_WERROR)
  target_compile_options(stereomap_flags INTERFACE -Werror)
endif()
# float-cast-overflow is not part of GCC's `undefined` (it is of clang's): named, so that a huge
# double cast to int in a reader is caught under both.
if(STEREOMAP_SANITIZE OR STEREOMAP_FUZZ)
  set(stereomap_sanitizers address,undefined,float-cast-overflow)
  if(STEREOMAP_FUZZ)
    # The library gets libFuzzer's coverage hooks; only the harnesses link its main (fuzz/).
    set(stereomap_sanitizers fuzzer-no-link,${stereomap_sanitizers})
  endif()
  target_compile_options(stereomap_flags INTERFACE -fsanitize=${stereomap_sanitizers}
    -fno-sanitize-recover=undefined,float-cast-overflow -fno-omit-frame-pointer)
  target_link_options(stereomap_flags INTERFACE -fsanitize=${stereomap_sanitizers})
  # GCC 12's -Wmaybe-uninitialized reports std::optional moves under ASan at -O1 that its -O3
  # build does not (false positives, GCC bug 105562 and kin); the Release build, which has the
  # same code without the instrumentation, keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(stereomap_flags INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()

# stereomap_add_module(NAME SOURCES a.cpp ... DEPS target ... TESTS a_test.cpp ...)
# Makes the library stereomap_<name> with alias stereomap::<name>, and, when tests are on, one
# gtest binary <name>_test registered with ctest.
function(stereomap_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;TESTS;TEST_DEPS" ${ARGN})
  set(target stereomap_${name})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(stereomap::${name} ALIAS ${target})
  # Installed as stereomap::<name> too (cmake/StereomapInstall.cmake).
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE stereomap_flags)
  if(STEREOMAP_BUILD_TESTS AND ARG_TESTS)
    add_executable(${name}_test ${ARG_TESTS})
    target_link_libraries(${name}_test PRIVATE ${target} ${ARG_TEST_DEPS} GTest::gtest_main
      stereomap_flags)
    target_compile_definitions(${name}_test PRIVATE
      STEREOMAP_OPENCV_DATA="/usr/share/doc/opencv-doc/examples/data")
    gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
endfunction()
