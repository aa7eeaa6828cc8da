# The fuzz harnesses, one per parser of hostile input (see fuzz/README.md).
# - STEREOMAP_FUZZ=ON (clang only): libFuzzer binaries <name>_fuzzer. The library is instrumented
#   through stereomap_flags (cmake/StereomapModule.cmake); the harnesses link libFuzzer's main.
# - Otherwise, with the tests: <name>_replay, the same harness with fuzz/replay_main.cpp, and a
#   ctest test fuzz_replay.<name> (label `fuzz`) that runs it over fuzz/corpus/<name> and then
#   over STEREOMAP_FUZZ_MUTANTS mutants of it made from a fixed seed. In the sanitizer build that
#   is CI's short run of every harness; in the others a regression test of every past finding.
set(stereomap_fuzzers
  calib config scene poses_csv sonar_csv kitti map_yaml plane_data sonar_data doorways
  fit_distance image url_path eval merge)
set(stereomap_fuzz_libs stereomap::core stereomap::io stereomap::mapping stereomap::pipeline
  stereomap::sim stereomap::viewer stereomap_flags)
if(STEREOMAP_FUZZ)
  add_custom_target(stereomap_fuzzers)
  foreach(name ${stereomap_fuzzers})
    add_executable(${name}_fuzzer ${name}_fuzzer.cpp)
    target_include_directories(${name}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name}_fuzzer PRIVATE ${stereomap_fuzz_libs})
    target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
    add_dependencies(stereomap_fuzzers ${name}_fuzzer)
  endforeach()
elseif(STEREOMAP_BUILD_TESTS)
  # 10 000 mutants take 0.5-1.2 s a harness under ASan+UBSan here (docs/reliability.md).
  set(STEREOMAP_FUZZ_MUTANTS 10000 CACHE STRING "Mutants each fuzz_replay test runs")
  # The replay driver once for all harnesses.
  add_library(stereomap_fuzz_replay_main OBJECT replay_main.cpp)
  target_link_libraries(stereomap_fuzz_replay_main PRIVATE stereomap_flags)
  foreach(name ${stereomap_fuzzers})
    add_executable(${name}_replay ${name}_fuzzer.cpp $<TARGET_OBJECTS:stereomap_fuzz_replay_main>)
    target_include_directories(${name}_replay PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name}_replay PRIVATE ${stereomap_fuzz_libs})
    add_test(NAME fuzz_replay.${name}
      COMMAND ${name}_replay --mutants ${STEREOMAP_FUZZ_MUTANTS} --seed 1
        ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endforeach()
endif()
