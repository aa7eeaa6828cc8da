# The ROS 1 parts (docs/ros.md), built only where Debian's ROS packages are (STEREOMAP_ROS).
# bag_file.cpp and ros_connection.cpp are the files that include ROS headers, and are C++17:
# Debian 12's generated ROS 1 messages do not compile as C++20 (bag_file.h).
stereomap_add_module(rosbag
  SOURCES bag_file.cpp
  DEPS stereomap::core opencv_core stereomap_ros_deps)
set_target_properties(stereomap_rosbag PROPERTIES CXX_STANDARD 17)
stereomap_add_module(roslink
  SOURCES ros_connection.cpp
  DEPS stereomap::rosbag stereomap_ros_deps)
set_target_properties(stereomap_roslink PROPERTIES CXX_STANDARD 17)
stereomap_add_module(ros
  SOURCES bag_input.cpp bag_output.cpp stereo_frames.cpp live_node.cpp
  DEPS stereomap::rosbag stereomap::roslink stereomap::pipeline stereomap::io opencv_imgproc
  TESTS bag_input_test.cpp)
