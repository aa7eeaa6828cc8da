# What `cmake --install` puts where, and the Debian packages CPack makes of it (docs/packaging.md):
#   component runtime (package stereomap):     bin/stereomap, its man page and its bash and zsh
#     completions (written by the binary: apps/stereomap/cli_docs.h)
#   component dev     (package stereomap-dev): the library modules that need only Debian's -dev
#     packages (static libraries), their headers, and the CMake package: find_package(stereomap)
#     gives stereomap::core, ::stereo, ::vision, ::mapping, ::io, ::sim, ::pipeline, ::viewer.
# The fleet and ROS modules stay out of the dev package for now: their targets carry
# libmosquitto's and ROS's own targets, which the exported package would have to find again.
include(CMakePackageConfigHelpers)

set(stereomap_installed_modules core stereo vision mapping io sim pipeline viewer)
set(stereomap_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/stereomap)

install(TARGETS stereomap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(FILES ${CMAKE_BINARY_DIR}/share/man/man1/stereomap.1
  DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT runtime)
install(FILES ${CMAKE_BINARY_DIR}/share/bash-completion/completions/stereomap
  DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions COMPONENT runtime)
install(FILES ${CMAKE_BINARY_DIR}/share/zsh/vendor-completions/_stereomap
  DESTINATION ${CMAKE_INSTALL_DATADIR}/zsh/vendor-completions COMPONENT runtime)

list(TRANSFORM stereomap_installed_modules PREPEND stereomap_ OUTPUT_VARIABLE stereomap_lib_targets)
install(TARGETS ${stereomap_lib_targets} stereomap_flags EXPORT stereomapTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
foreach(module ${stereomap_installed_modules})
  install(DIRECTORY stereomap/${module}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/stereomap/${module}
    COMPONENT dev FILES_MATCHING PATTERN "*.h"
    PATTERN "test_*.h" EXCLUDE PATTERN "*_test_util.h" EXCLUDE PATTERN "assets" EXCLUDE)
endforeach()
install(EXPORT stereomapTargets NAMESPACE stereomap:: DESTINATION ${stereomap_cmake_dir}
  COMPONENT dev)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/stereomapConfig.cmake
  "# find_package(stereomap): the targets stereomap::<module> (docs/packaging.md).\n"
  "include(\${CMAKE_CURRENT_LIST_DIR}/StereomapDependencies.cmake)\n"
  "include(\${CMAKE_CURRENT_LIST_DIR}/stereomapTargets.cmake)\n")
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/stereomapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/stereomapConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/stereomapConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/StereomapDependencies.cmake
  ${PROJECT_SOURCE_DIR}/cmake/StereomapOpenCV.cmake
  DESTINATION ${stereomap_cmake_dir} COMPONENT dev)

# Two .deb packages: stereomap (the command; its dependencies are the Debian runtime packages
# of the libraries it links, found by dpkg-shlibdeps) and stereomap-dev (what a C++ project
# builds against; it depends on the -dev packages whose headers stereomap's include).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME stereomap)
set(CPACK_PACKAGE_VENDOR "stereomap")
set(CPACK_PACKAGE_CONTACT "stereomap developers <stereomap@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "2D maps of a robot's surroundings in real time from a stereo camera")
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME stereomap)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME stereomap-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "libopencv-core-dev, libopencv-imgproc-dev, \
libopencv-imgcodecs-dev, libopencv-calib3d-dev, libopencv-videoio-dev, libyaml-cpp-dev, \
nlohmann-json3-dev, libcpp-httplib-dev, pkg-config")
include(CPack)
