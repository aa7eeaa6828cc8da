# One source file per subcommand; each registers itself (see command.h).
add_executable(stereomap
  main.cpp
  cli_docs.cpp
  cmd_calibrate.cpp
  cmd_config.cpp
  cmd_demo.cpp
  cmd_disparity.cpp
  cmd_eval.cpp
  cmd_eval_disparity.cpp
  cmd_fit_distance.cpp
  cmd_merge.cpp
  cmd_planes.cpp
  cmd_rectify.cpp
  cmd_ros.cpp
  cmd_run.cpp
  cmd_simulate.cpp
  cmd_view.cpp
)
target_link_libraries(stereomap PRIVATE CLI11::CLI11 stereomap::core stereomap::io
  stereomap::stereo stereomap::vision stereomap::mapping stereomap::pipeline stereomap::sim stereomap::viewer
  nlohmann_json::nlohmann_json stereomap_flags)
target_include_directories(stereomap PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(stereomap PRIVATE STEREOMAP_VERSION="${PROJECT_VERSION}")

# The man page and the completion scripts, made by the binary from its own option declarations
# (cli_docs.h) and installed with it (cmake/StereomapInstall.cmake).
set(stereomap_generated_docs ${CMAKE_BINARY_DIR}/share/man/man1/stereomap.1
  ${CMAKE_BINARY_DIR}/share/bash-completion/completions/stereomap
  ${CMAKE_BINARY_DIR}/share/zsh/vendor-completions/_stereomap)
add_custom_command(OUTPUT ${stereomap_generated_docs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/share/man/man1
          ${CMAKE_BINARY_DIR}/share/bash-completion/completions
          ${CMAKE_BINARY_DIR}/share/zsh/vendor-completions
  COMMAND sh -c "\"$1\" man > \"$2\" && \"$1\" completion bash > \"$3\" && \"$1\" completion zsh > \"$4\""
          sh $<TARGET_FILE:stereomap> ${stereomap_generated_docs}
  DEPENDS stereomap
  COMMENT "Writing the man page and the completion scripts"
  VERBATIM)
add_custom_target(stereomap_docs ALL DEPENDS ${stereomap_generated_docs})
if(STEREOMAP_HAVE_ROS)
  target_link_libraries(stereomap PRIVATE stereomap::ros)
  target_compile_definitions(stereomap PRIVATE STEREOMAP_HAVE_ROS=1)
else()
  target_compile_definitions(stereomap PRIVATE STEREOMAP_HAVE_ROS=0)
endif()
# The fleet's commands and `run --publish` where libmosquitto was found (stereomap/fleet).
if(TARGET stereomap_fleet)
  target_sources(stereomap PRIVATE cmd_master.cpp cmd_fleet_sim.cpp)
  target_link_libraries(stereomap PRIVATE stereomap::fleet)
  target_compile_definitions(stereomap PRIVATE STEREOMAP_HAVE_MQTT=1)
endif()

if(STEREOMAP_BUILD_TESTS)
  # End-to-end checks of the calibrate and rectify commands (exit codes, one-line errors).
  add_test(NAME cli_calibrate_rectify
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_rectify_cli_test.sh $<TARGET_FILE:stereomap>
      /usr/share/doc/opencv-doc/examples/data)
  set_tests_properties(cli_calibrate_rectify PROPERTIES LABELS cli)

  # End-to-end tests of a command run the built binary; one test binary per command file.
  add_executable(cmd_planes_test cmd_planes_test.cpp)
  target_link_libraries(cmd_planes_test PRIVATE stereomap::io stereomap::vision
    nlohmann_json::nlohmann_json GTest::gtest_main stereomap_flags)
  target_compile_definitions(cmd_planes_test PRIVATE STEREOMAP_CLI="$<TARGET_FILE:stereomap>")
  add_dependencies(cmd_planes_test stereomap)
  gtest_discover_tests(cmd_planes_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
endif()
