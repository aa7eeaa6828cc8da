# One source file per subcommand; each registers itself (see command.h).
add_executable(stereomap
  main.cpp
  cmd_simulate.cpp
)
target_link_libraries(stereomap PRIVATE CLI11::CLI11 stereomap::core stereomap::io stereomap::sim stereomap_flags)
target_include_directories(stereomap PRIVATE ${PROJECT_SOURCE_DIR})
