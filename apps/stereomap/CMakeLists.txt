# One source file per subcommand; each registers itself (see command.h).
add_executable(stereomap
  main.cpp
  cmd_demo.cpp
  cmd_disparity.cpp
  cmd_eval_disparity.cpp
)
target_link_libraries(stereomap PRIVATE CLI11::CLI11 stereomap::core stereomap::io
  stereomap::stereo nlohmann_json::nlohmann_json stereomap_flags)
target_include_directories(stereomap PRIVATE ${PROJECT_SOURCE_DIR})
# The demo's input: the Aloe pair shipped with opencv-doc.
target_compile_definitions(stereomap PRIVATE
  STEREOMAP_OPENCV_DATA="/usr/share/doc/opencv-doc/examples/data")
