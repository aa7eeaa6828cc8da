stereomap_add_module(pipeline
  SOURCES read_ahead.cpp timing.cpp config.cpp pipeline.cpp inputs.cpp runner.cpp sinks.cpp
          thumbnails.cpp
  DEPS stereomap::core stereomap::io stereomap::stereo stereomap::vision stereomap::mapping
       yaml-cpp nlohmann_json::nlohmann_json Threads::Threads
  TESTS read_ahead_test.cpp config_test.cpp inputs_test.cpp thumbnails_test.cpp runner_test.cpp)
if(TARGET pipeline_test)
  # config_test checks docs/configuration.md against the declared keys.
  target_compile_definitions(pipeline_test PRIVATE STEREOMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
