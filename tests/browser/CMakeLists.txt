# Browser tests of the map viewer: Node's test runner drives Debian's Chromium through
# playwright-core (tests/browser/package.json; `npm ci` here installs it, scripts/test.sh does
# that when node_modules is missing). Also the node unit tests of the page's JavaScript modules.

# A scripted producer for the live protocol's edge cases (resync, fov, images); live_run.test.mjs
# checks the same page against the real `stereomap run --serve`.
add_executable(viewer_live_producer live_producer.cpp)
target_link_libraries(viewer_live_producer PRIVATE stereomap::viewer stereomap_flags)

find_program(STEREOMAP_NODE node)
if(NOT STEREOMAP_NODE)
  message(WARNING "node not found: the viewer's JavaScript and browser tests are not registered")
  return()
endif()
# Node 18 (Debian 12's nodejs) is the oldest that runs them: node:test, and playwright-core
# 1.61, the last release that supports it (package.json).
execute_process(COMMAND ${STEREOMAP_NODE} --version OUTPUT_VARIABLE stereomap_node_version
  OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REGEX REPLACE "^v([0-9]+).*" "\\1" stereomap_node_major "${stereomap_node_version}")
if(stereomap_node_major LESS 18)
  message(WARNING "node ${stereomap_node_version} is older than 18: the viewer's JavaScript "
    "and browser tests are not registered")
  return()
endif()

set(browser_artifacts ${CMAKE_BINARY_DIR}/browser-artifacts)
set(browser_env
  STEREOMAP_BIN=$<TARGET_FILE:stereomap>
  STEREOMAP_LIVE_PRODUCER=$<TARGET_FILE:viewer_live_producer>
  STEREOMAP_ARTIFACTS=${browser_artifacts}
  STEREOMAP_CHROMIUM=/usr/bin/chromium
  STEREOMAP_MOSQUITTO=/usr/sbin/mosquitto)

# The page's modules on their own (no browser): .cd parsing, map files, view geometry.
add_test(NAME viewer_js_unit
  COMMAND ${STEREOMAP_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/unit/
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(viewer_js_unit PROPERTIES LABELS "js" TIMEOUT 120)

set(browser_tests viewer live live_run large overlay thumbnails)
# `master --serve` with a broker of its own and fleet-sim: where the fleet is built.
if(TARGET stereomap_fleet)
  list(APPEND browser_tests master)
endif()
foreach(name ${browser_tests})
  add_test(NAME viewer_browser_${name}
    COMMAND ${STEREOMAP_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/${name}.test.mjs
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(viewer_browser_${name} PROPERTIES
    LABELS "browser" TIMEOUT 300 ENVIRONMENT "${browser_env}"
    # One Chromium at a time: the machine has two cores.
    RESOURCE_LOCK chromium)
endforeach()
