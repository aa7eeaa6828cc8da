stereomap_add_module(io
  SOURCES images.cpp calib.cpp ros_map.cpp kitti.cpp video_source.cpp
  DEPS stereomap::core opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio yaml-cpp
  TESTS images_test.cpp calib_test.cpp ros_map_test.cpp kitti_test.cpp video_source_test.cpp)
