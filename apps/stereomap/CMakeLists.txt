# One source file per subcommand; each registers itself (see command.h).
add_executable(stereomap
  main.cpp
  cmd_planes.cpp
)
target_link_libraries(stereomap PRIVATE CLI11::CLI11 stereomap::core stereomap::io
  stereomap::vision nlohmann_json::nlohmann_json stereomap_flags)
target_include_directories(stereomap PRIVATE ${PROJECT_SOURCE_DIR})

# End-to-end tests of a command run the built binary; one test binary per command file.
if(STEREOMAP_BUILD_TESTS)
  add_executable(cmd_planes_test cmd_planes_test.cpp)
  target_link_libraries(cmd_planes_test PRIVATE stereomap::io stereomap::vision
    nlohmann_json::nlohmann_json GTest::gtest_main stereomap_flags)
  target_compile_definitions(cmd_planes_test PRIVATE STEREOMAP_CLI="$<TARGET_FILE:stereomap>")
  add_dependencies(cmd_planes_test stereomap)
  gtest_discover_tests(cmd_planes_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
endif()
