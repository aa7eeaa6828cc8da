# libFuzzer harnesses, one per parser (STEREOMAP_FUZZ=ON, clang only; see fuzz/README.md). The
# library is instrumented through stereomap_flags (cmake/StereomapModule.cmake); the harnesses
# link libFuzzer's main.
set(stereomap_fuzzers
  calib config scene poses_csv sonar_csv kitti map_yaml plane_data sonar_data doorways
  fit_distance image url_path eval merge)
add_custom_target(stereomap_fuzzers)
foreach(name ${stereomap_fuzzers})
  add_executable(${name}_fuzzer ${name}_fuzzer.cpp)
  target_include_directories(${name}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name}_fuzzer PRIVATE stereomap::core stereomap::io stereomap::mapping
    stereomap::pipeline stereomap::sim stereomap::viewer stereomap_flags)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  add_dependencies(stereomap_fuzzers ${name}_fuzzer)
endforeach()
