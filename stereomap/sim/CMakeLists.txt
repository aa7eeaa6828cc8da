stereomap_add_module(sim
  SOURCES scene.cpp builtin_scenes.cpp rng.cpp texture.cpp world.cpp renderer.cpp
          trajectory.cpp sonar.cpp ground_truth.cpp simulate.cpp
  DEPS stereomap::core stereomap::io nlohmann_json::nlohmann_json
  TESTS scene_test.cpp renderer_test.cpp sensors_test.cpp ground_truth_test.cpp
        simulate_test.cpp rectify_rendered_test.cpp
  # The Rectifier is tested on rendered pairs here (sim may use the library, not the reverse).
  TEST_DEPS stereomap::stereo opencv_calib3d opencv_imgproc)
