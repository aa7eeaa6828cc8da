# Google Benchmark binaries, one per module; run Release builds only (scripts/bench.sh).
function(stereomap_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark stereomap_flags)
  target_compile_definitions(${name} PRIVATE
    STEREOMAP_OPENCV_DATA="/usr/share/doc/opencv-doc/examples/data")
endfunction()

stereomap_add_benchmark(rectify_bench rectify_bench.cpp)
target_link_libraries(rectify_bench PRIVATE stereomap::stereo)
stereomap_add_benchmark(vision_bench vision_bench.cpp)
# The fixture's disparity comes from our Birchfield–Tomasi matcher (stereo).
target_link_libraries(vision_bench PRIVATE stereomap::vision stereomap::stereo opencv_imgcodecs
  opencv_imgproc)
stereomap_add_benchmark(viewer_bench viewer_bench.cpp)
target_link_libraries(viewer_bench PRIVATE stereomap::viewer)
stereomap_add_benchmark(stereo_bench stereo_bench.cpp)
target_link_libraries(stereo_bench PRIVATE stereomap::stereo opencv_imgcodecs)
stereomap_add_benchmark(mapping_bench mapping_bench.cpp)
target_link_libraries(mapping_bench PRIVATE stereomap::mapping stereomap::io opencv_imgproc)
stereomap_add_benchmark(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE stereomap::sim)
stereomap_add_benchmark(pipeline_bench pipeline_bench.cpp)
target_link_libraries(pipeline_bench PRIVATE stereomap::pipeline stereomap::sim)
target_compile_definitions(pipeline_bench PRIVATE
  STEREOMAP_TEST_KITTI="${PROJECT_SOURCE_DIR}/tests/data/kitti-excerpt")
