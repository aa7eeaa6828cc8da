# A project outside stereomap that uses its installed CMake package, as a user's would
# (tests/package/check_package.sh builds it against a scratch install).
cmake_minimum_required(VERSION 3.25)
project(stereomap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(stereomap 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE stereomap::pipeline stereomap::stereo stereomap::io)
