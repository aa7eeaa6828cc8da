stereomap_add_module(core
  SOURCES progress.cpp files.cpp
  DEPS opencv_core
  TESTS core_test.cpp)
