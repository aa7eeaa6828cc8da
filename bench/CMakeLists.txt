# Google Benchmark binaries, one per module; run Release builds only (scripts/bench.sh).
function(stereomap_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark stereomap_flags)
  target_compile_definitions(${name} PRIVATE
    STEREOMAP_OPENCV_DATA="/usr/share/doc/opencv-doc/examples/data")
endfunction()

stereomap_add_benchmark(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE stereomap::sim)
