stereomap_add_module(pipeline
  SOURCES read_ahead.cpp timing.cpp
  DEPS stereomap::core stereomap::io Threads::Threads
  TESTS read_ahead_test.cpp)
