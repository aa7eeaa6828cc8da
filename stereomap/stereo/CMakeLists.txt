stereomap_add_module(stereo
  SOURCES calibration.cpp rectify.cpp
  DEPS stereomap::core stereomap::io opencv_core opencv_imgproc opencv_calib3d
  TESTS calibration_test.cpp rectify_test.cpp
  TEST_DEPS opencv_imgcodecs)
