stereomap_add_module(io
  SOURCES images.cpp calib.cpp ros_map.cpp dataset.cpp
  DEPS stereomap::core opencv_core opencv_imgproc opencv_imgcodecs yaml-cpp
  TESTS images_test.cpp calib_test.cpp ros_map_test.cpp dataset_test.cpp)
