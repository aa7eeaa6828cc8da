# OpenCV: the five modules stereomap uses, as the imported targets opencv_<module>.
# Debian's libopencv-dev (the only package with OpenCVConfig.cmake) depends on every OpenCV
# module's -dev package, VTK and more; scripts/setup.sh installs only the five modules' -dev
# packages (docs/dependencies.md). So OpenCV's CMake package is used where it is installed, and
# otherwise the same targets are made here from the modules' headers and shared libraries.
set(stereomap_opencv_modules core imgproc imgcodecs calib3d videoio)
find_package(OpenCV 4 QUIET COMPONENTS ${stereomap_opencv_modules})
if(OpenCV_FOUND)
  message(STATUS "stereomap: OpenCV ${OpenCV_VERSION} (its CMake package)")
  return()
endif()

find_path(STEREOMAP_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
if(NOT STEREOMAP_OPENCV_INCLUDE_DIR)
  message(FATAL_ERROR "OpenCV 4 not found: install libopencv-core-dev and the other modules' "
    "-dev packages (scripts/setup.sh does), or set CMAKE_PREFIX_PATH to an OpenCV install")
endif()
file(STRINGS "${STEREOMAP_OPENCV_INCLUDE_DIR}/opencv2/core/version.hpp" stereomap_cv_version
  REGEX "^#define CV_VERSION_(MAJOR|MINOR|REVISION) +[0-9]+")
string(REGEX REPLACE ".*MAJOR +([0-9]+).*MINOR +([0-9]+).*REVISION +([0-9]+).*" "\\1.\\2.\\3"
  OpenCV_VERSION "${stereomap_cv_version}")
if(OpenCV_VERSION VERSION_LESS 4)
  message(FATAL_ERROR "OpenCV ${OpenCV_VERSION} in ${STEREOMAP_OPENCV_INCLUDE_DIR}: 4 or later needed")
endif()
foreach(module ${stereomap_opencv_modules})
  find_library(STEREOMAP_OPENCV_${module}_LIBRARY opencv_${module})
  if(NOT STEREOMAP_OPENCV_${module}_LIBRARY)
    message(FATAL_ERROR "OpenCV's ${module} module not found: install libopencv-${module}-dev")
  endif()
  add_library(opencv_${module} SHARED IMPORTED)
  set_target_properties(opencv_${module} PROPERTIES
    IMPORTED_LOCATION "${STEREOMAP_OPENCV_${module}_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${STEREOMAP_OPENCV_INCLUDE_DIR}")
endforeach()
set(OpenCV_FOUND TRUE)
message(STATUS "stereomap: OpenCV ${OpenCV_VERSION} (the modules' -dev packages, no CMake package)")
