# One source file per subcommand; each registers itself (see command.h).
add_executable(stereomap
  main.cpp
  cmd_fit_distance.cpp
  cmd_merge.cpp
)
target_link_libraries(stereomap PRIVATE CLI11::CLI11 stereomap::core stereomap::mapping stereomap::io
  stereomap_flags)
target_include_directories(stereomap PRIVATE ${PROJECT_SOURCE_DIR})
