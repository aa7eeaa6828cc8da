# The map viewer: an HTTP server (cpp-httplib) for a run folder and a live channel, with the web
# page's files compiled in.

# The page, listed rather than globbed so that a new file is a deliberate change here.
set(viewer_assets
  index.html
  viewer.css
  app.mjs
  cd.mjs
  cd_worker.mjs
  rosmap.mjs
  view.mjs
  live.mjs
  overlay.mjs
  thumbs.mjs
)
list(TRANSFORM viewer_assets PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/assets/ OUTPUT_VARIABLE viewer_asset_paths)
set(viewer_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp)
add_custom_command(
  OUTPUT ${viewer_assets_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${viewer_assets_cpp}
          -DBASE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/assets "-DFILES=${viewer_assets}"
          -DNAMESPACE=stereomap::viewer -DHEADER=stereomap/viewer/assets.h
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${viewer_asset_paths} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding the viewer's page"
  VERBATIM)

stereomap_add_module(viewer
  SOURCES server.cpp live_channel.cpp robot_layers.cpp url_paths.cpp ${viewer_assets_cpp}
  DEPS stereomap::core stereomap::io httplib::httplib Threads::Threads
  TESTS url_paths_test.cpp live_channel_test.cpp server_test.cpp)

if(STEREOMAP_BUILD_TESTS)
  target_compile_definitions(viewer_test PRIVATE
    STEREOMAP_VIEWER_ASSETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets")
endif()
