stereomap_add_module(mapping
  SOURCES grid.cpp distance.cpp projection.cpp frame_cells.cpp occupancy.cpp sonar.cpp
          map_metrics.cpp
  DEPS stereomap::core
  TESTS grid_test.cpp rasterize_test.cpp distance_test.cpp projection_test.cpp
        occupancy_test.cpp sonar_test.cpp map_metrics_test.cpp
  TEST_DEPS opencv_imgproc)
