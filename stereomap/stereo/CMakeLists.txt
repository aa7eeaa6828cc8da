stereomap_add_module(stereo
  SOURCES matcher.cpp birchfield_tomasi.cpp semi_global.cpp metrics.cpp camera_calibration.cpp
          calibration.cpp rectify.cpp
  DEPS stereomap::core opencv_core opencv_imgproc opencv_calib3d
  TESTS matcher_test.cpp birchfield_tomasi_test.cpp semi_global_test.cpp metrics_test.cpp calibration_test.cpp
    rectify_test.cpp
  TEST_DEPS opencv_imgcodecs)
