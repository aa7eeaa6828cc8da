stereomap_add_module(io
  SOURCES images.cpp calib.cpp
  DEPS stereomap::core opencv_core opencv_imgproc opencv_imgcodecs yaml-cpp
  TESTS images_test.cpp calib_test.cpp)
