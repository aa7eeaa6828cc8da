# End-to-end and browser tests (unit tests sit beside the code).
add_subdirectory(browser)
# End-to-end tests of the `stereomap` binary (label `cli`); unit tests sit beside the code.
set(STEREOMAP_TEST_DATA /usr/share/doc/opencv-doc/examples/data)
# Patterns may not contain ";" (a CMake list separator): use "." for it.

# stereomap_discovered_labels(TARGET LABEL...): gives every test gtest_discover_tests found in
# TARGET these labels. `gtest_discover_tests(... PROPERTIES LABELS "a;b")` keeps only "a" (CMake
# 3.25 spreads the list over set_tests_properties' arguments, so "b" became a property name), and
# the sanitizer run's -LE fleet_e2e matched no test.
function(stereomap_discovered_labels target)
  set(script ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${script} "if(DEFINED ${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${ARGN}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()
set(expect_error ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_error.sh)

# stereomap_cli_error(NAME PATTERN ARGS...): `stereomap ARGS` exits 2 with one matching line.
function(stereomap_cli_error name pattern)
  add_test(NAME cli.${name}
    COMMAND bash ${expect_error} 2 ${pattern} $<TARGET_FILE:stereomap> ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli)
endfunction()

stereomap_cli_error(disparity_missing_file
  "^stereomap disparity: /nonexistent/left.png: no such file$"
  disparity /nonexistent/left.png ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png)
stereomap_cli_error(disparity_sizes_differ
  "^stereomap disparity: .*/aloeL.jpg is 1282x1110 but .*/left01.jpg is 640x480: sizes must be equal$"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/left01.jpg -o unused.png)
stereomap_cli_error(disparity_bad_max_disparity
  "^stereomap disparity: --max-disparity = 300: must be in \\[1, 255\\]$"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png
  --max-disparity 300)
stereomap_cli_error(disparity_unknown_preset
  "^stereomap disparity: --preset: fast not in [{]default,thesis-corridor,thesis-lowlight,thesis-open-area,birchfield[}] \\(see --help\\)$"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png
  --preset fast)
stereomap_cli_error(disparity_missing_output
  "--output is required"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg)
stereomap_cli_error(eval_missing_file
  "^stereomap eval-disparity: /nonexistent/out.png: no such file$"
  eval-disparity /nonexistent/out.png --gt ${STEREOMAP_TEST_DATA}/aloeGT.png)
stereomap_cli_error(eval_sizes_differ
  "^stereomap eval-disparity: .*/aloeGT.png is 1282x1110 but .*/left01.jpg is 640x480: sizes must be equal"
  eval-disparity ${STEREOMAP_TEST_DATA}/left01.jpg --gt ${STEREOMAP_TEST_DATA}/aloeGT.png)

# Mistakes on the command line (issue 20): a suggestion, choices checked while parsing.
stereomap_cli_error(unknown_command_suggests_the_nearest
  "^stereomap: unknown command 'rnu' \\(did you mean 'run'\\?\\) \\(see --help\\)$" rnu)
stereomap_cli_error(unknown_top_option_suggests_the_nearest
  "^stereomap: unknown option '--verison' \\(did you mean '--version'\\?\\)" --verison)
stereomap_cli_error(unknown_command_option_suggests_the_nearest
  "^stereomap view: unknown option '--prot' \\(did you mean '--port'\\?\\) \\(see --help\\)$"
  view --prot 0)
stereomap_cli_error(no_command_lists_the_commands
  "^stereomap: a command is required: calibrate, config, demo, .*, run, simulate, view \\(see --help\\)$")
# --port and --bind without --serve: nothing would listen, so they are refused while parsing.
stereomap_cli_error(run_port_needs_serve
  "^stereomap run: --port requires --serve \\(see --help\\)$" run unused-input -o unused-run --port 5)
stereomap_cli_error(run_matcher_is_checked_while_parsing
  "^stereomap run: --matcher: foo not in [{]sgm,bt,opencv-bm,opencv-sgbm,ground-truth[}]"
  run unused-input -o unused-run --matcher foo)
stereomap_cli_error(run_save_thumbnails_needs_a_positive_n
  "^stereomap run: --save-thumbnails=N: N must be in \\[1, 100000\\] \\(without =N: every frame\\)$"
  run unused-input -o unused-run --save-thumbnails=0)
add_test(NAME cli.man_page_and_completions
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_docs.sh $<TARGET_FILE:stereomap>)
set_tests_properties(cli.man_page_and_completions PROPERTIES LABELS cli)
# Every docs/... path the repository names exists (issue 19).
add_test(NAME docs.named_paths_exist
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs_paths.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.named_paths_exist PROPERTIES LABELS unit)
add_test(NAME cli.help_command_is_the_command_help COMMAND stereomap help run)
set_tests_properties(cli.help_command_is_the_command_help PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "Usage: stereomap run \\[OPTIONS\\] input.*-o,--output DIR")

stereomap_cli_error(run_ground_truth_needs_a_data_set
  "^stereomap run: .*/aloeL.jpg: not a data set. --matcher ground-truth needs a simulated data set with gt/disparity$"
  run ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused-run --matcher ground-truth)
stereomap_cli_error(run_ground_truth_names_the_missing_folder
  "^stereomap run: .*/data/gt/disparity: no such folder. --matcher ground-truth needs a simulated data set with gt/disparity$"
  run ${STEREOMAP_TEST_DATA} -o unused-run --matcher ground-truth)

stereomap_cli_error(run_empty_range_window
  "^stereomap run: matcher.max_disparity = 16 sees nothing nearer than 23738 mm, beyond meld.max_range_mm/projection.max_range_mm = 19490 mm: nothing would be mapped \\(fx·B = 379814 px·mm\\)$"
  run ${CMAKE_CURRENT_SOURCE_DIR}/data/kitti-excerpt -o unused-run --max-disparity 16)

# --set KEY=VALUE and `stereomap config` (issue 19): checked as the file reader checks a key.
stereomap_cli_error(run_set_is_checked_as_a_file_key_is
  "^stereomap run: --set matcher.sgm.p1=300: matcher.sgm.p1 = 300: must be in \\[1, 255\\]$"
  run unused-input -o unused-run --set matcher.sgm.p1=300)
stereomap_cli_error(run_max_disparity_is_a_setting_of_its_key
  "^stereomap run: --max-disparity 300: matcher.max_disparity = 300: must be in \\[1, 255\\]$"
  run unused-input -o unused-run --max-disparity 300)
stereomap_cli_error(config_set_names_an_unknown_key
  "^stereomap config: --set matcher.max_disparty=3: matcher.max_disparty: unknown key"
  config --set matcher.max_disparty=3)
add_test(NAME cli.config_set_is_a_key_of_the_file
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/config_set.sh $<TARGET_FILE:stereomap>
    ${STEREOMAP_TEST_DATA} ${CMAKE_CURRENT_BINARY_DIR}/cli/config_set)
set_tests_properties(cli.config_set_is_a_key_of_the_file PROPERTIES LABELS cli)

add_test(NAME cli.disparity_writes_16bit_png
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/disparity_png.sh $<TARGET_FILE:stereomap>
    ${STEREOMAP_TEST_DATA} ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(cli.disparity_writes_16bit_png PROPERTIES LABELS cli)

add_test(NAME cli.preset_names_are_one_vocabulary
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/preset_names.sh $<TARGET_FILE:stereomap>
    ${STEREOMAP_TEST_DATA} ${CMAKE_CURRENT_BINARY_DIR}/cli/presets)
set_tests_properties(cli.preset_names_are_one_vocabulary PROPERTIES LABELS cli)

add_test(NAME cli.disparity_sgm_beats_sgbm_on_aloe
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/disparity_sgm_aloe.sh $<TARGET_FILE:stereomap>
    ${STEREOMAP_TEST_DATA} ${CMAKE_CURRENT_BINARY_DIR}/cli/sgm)
set_tests_properties(cli.disparity_sgm_beats_sgbm_on_aloe PROPERTIES LABELS cli)
stereomap_cli_error(disparity_sgm_bad_paths
  "^stereomap disparity: --paths = 6: must be 4 or 8$"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png
  --paths 6)
stereomap_cli_error(disparity_sgm_p1_above_p2
  "^stereomap disparity: --p2 = 40: must be greater than matcher.sgm.p1 = 50$"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png
  --p1 50 --p2 40)

# The README's main job: `stereomap demo` in a fresh folder, twice.
add_test(NAME cli.demo_maps_the_corridor
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/demo.sh $<TARGET_FILE:stereomap>
    ${CMAKE_CURRENT_BINARY_DIR}/cli/demo)
set_tests_properties(cli.demo_maps_the_corridor PROPERTIES LABELS cli)

# `stereomap run` end to end on a simulated corridor (determinism, crash safety, input errors).
add_executable(run_e2e_test e2e/run_e2e_test.cpp)
target_include_directories(run_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(run_e2e_test PRIVATE stereomap::io nlohmann_json::nlohmann_json
  GTest::gtest_main stereomap_flags)
target_compile_definitions(run_e2e_test PRIVATE STEREOMAP_CLI="$<TARGET_FILE:stereomap>"
  STEREOMAP_TEST_KITTI="${CMAKE_CURRENT_SOURCE_DIR}/data/kitti-excerpt")
add_dependencies(run_e2e_test stereomap)
gtest_discover_tests(run_e2e_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
# `stereomap eval` on a short simulated corridor mapped by `run`: JSON keys and ranges, the
# measured figures of docs/accuracy.md ("Maps"), error lines.
add_executable(eval_cli_test cli/eval_test.cpp)
target_link_libraries(eval_cli_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main
  stereomap_flags)
target_compile_definitions(eval_cli_test PRIVATE STEREOMAP_CLI="$<TARGET_FILE:stereomap>")
add_dependencies(eval_cli_test stereomap)
add_test(NAME cli.eval_end_to_end COMMAND eval_cli_test)
set_tests_properties(cli.eval_end_to_end PROPERTIES LABELS cli)
stereomap_cli_error(eval_missing_run_folder
  "^stereomap eval: /nonexistent/run: no such folder$"
  eval /nonexistent/run --gt /nonexistent/data)
# `disparity --calib`: a raw calibration made by `stereomap calibrate` on the opencv-doc
# chessboard pairs (a fixture shared by the tests below; ctest runs it first).
# The tests below write into build/tests/cli, which must exist before the first of them runs.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cli)
set(doc_calib ${CMAKE_CURRENT_BINARY_DIR}/cli/doc_calib.yaml)
add_test(NAME cli.calibrate_doc_pairs
  COMMAND $<TARGET_FILE:stereomap> calibrate --left "${STEREOMAP_TEST_DATA}/left[0-9]*.jpg"
    --right "${STEREOMAP_TEST_DATA}/right[0-9]*.jpg" --board 9x6 --square 25 -o ${doc_calib})
set_tests_properties(cli.calibrate_doc_pairs PROPERTIES LABELS cli FIXTURES_SETUP doc_calib)

add_test(NAME cli.disparity_calib_rectifies_raw_pair
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/disparity_calib.sh $<TARGET_FILE:stereomap>
    ${STEREOMAP_TEST_DATA} ${CMAKE_CURRENT_BINARY_DIR}/cli ${doc_calib})
set_tests_properties(cli.disparity_calib_rectifies_raw_pair PROPERTIES LABELS cli
  FIXTURES_REQUIRED doc_calib)

stereomap_cli_error(disparity_calib_wrong_size
  "^stereomap disparity: .*/aloeL.jpg \\(calibration .*/doc_calib.yaml\\): left image is 1282x1110, the calibration is for 640x480$"
  disparity ${STEREOMAP_TEST_DATA}/aloeL.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png
  --calib ${doc_calib})
set_tests_properties(cli.disparity_calib_wrong_size PROPERTIES FIXTURES_REQUIRED doc_calib)
stereomap_cli_error(disparity_calib_right_wrong_size
  "^stereomap disparity: .*/aloeR.jpg \\(calibration .*/doc_calib.yaml\\): right image is 1282x1110, the calibration is for 640x480$"
  disparity ${STEREOMAP_TEST_DATA}/left01.jpg ${STEREOMAP_TEST_DATA}/aloeR.jpg -o unused.png
  --calib ${doc_calib})
set_tests_properties(cli.disparity_calib_right_wrong_size PROPERTIES FIXTURES_REQUIRED doc_calib)
stereomap_cli_error(disparity_calib_missing
  "^stereomap disparity: /nonexistent/calib.yaml: cannot open"
  disparity ${STEREOMAP_TEST_DATA}/left01.jpg ${STEREOMAP_TEST_DATA}/right01.jpg -o unused.png
  --calib /nonexistent/calib.yaml)

# `stereomap run RECORDING.bag` on bags written with the rosbag API (docs/ros.md); only where
# Debian's ROS packages are (STEREOMAP_ROS).
if(STEREOMAP_HAVE_ROS)
  # stereomap_ros_cli_test(NAME): the gtest binary of ros/NAME.cpp, which runs the stereomap
  # binary (STEREOMAP_CLI) on bags it writes with the rosbag API.
  function(stereomap_ros_cli_test name)
    add_executable(${name} ros/${name}.cpp)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE stereomap::ros stereomap::io
      nlohmann_json::nlohmann_json GTest::gtest_main stereomap_flags)
    target_compile_definitions(${name} PRIVATE STEREOMAP_CLI="$<TARGET_FILE:stereomap>")
    add_dependencies(${name} stereomap)
  endfunction()
  stereomap_ros_cli_test(bag_run_test)
  gtest_discover_tests(bag_run_test DISCOVERY_TIMEOUT 60)
  stereomap_discovered_labels(bag_run_test cli ros)
  # The live node against a ROS master of each test's own, fed by `rosbag play` (python3-rosmaster
  # and python3-rosbag, installed by scripts/test.sh). Label `ros_live` too, to pick them out.
  stereomap_ros_cli_test(live_node_test)
  gtest_discover_tests(live_node_test DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
  stereomap_discovered_labels(live_node_test cli ros ros_live)
  # A data set as a bag, for the speed table of docs/ros.md.
  add_executable(make_test_bag ros/make_test_bag.cpp)
  target_include_directories(make_test_bag PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(make_test_bag PRIVATE stereomap::ros stereomap::io stereomap_flags)
endif()

# The fleet over a real Mosquitto broker that each test starts on a free loopback port
# (tests/fleet; docs/fleet.md): built where libmosquitto is; the broker comes from Debian's
# mosquitto package, which scripts/test.sh installs.
if(TARGET stereomap_fleet)
  add_executable(fleet_e2e_test fleet/fleet_e2e_test.cpp)
  target_link_libraries(fleet_e2e_test PRIVATE stereomap::io PkgConfig::libmosquitto
    nlohmann_json::nlohmann_json httplib::httplib GTest::gtest_main stereomap_flags)
  target_compile_definitions(fleet_e2e_test PRIVATE STEREOMAP_CLI="$<TARGET_FILE:stereomap>"
    STEREOMAP_MOSQUITTO="/usr/sbin/mosquitto")
  add_dependencies(fleet_e2e_test stereomap)
  # Label `fleet_e2e` too: the sanitizer run in CI leaves these out (scripts/test.sh).
  gtest_discover_tests(fleet_e2e_test DISCOVERY_TIMEOUT 60)
  stereomap_discovered_labels(fleet_e2e_test cli fleet_e2e)

  # The fleet's options name their values as the other commands' do (FILE, DIR, URL, …):
  # CLI11 says TEXT for a string option without a type name.
  add_test(NAME cli.help_master_names_its_values COMMAND stereomap help master)
  set_tests_properties(cli.help_master_names_its_values PROPERTIES LABELS cli FAIL_REGULAR_EXPRESSION "TEXT"
    PASS_REGULAR_EXPRESSION "--broker URL.*-o,--output DIR.*--client-id ID.*--serve.*--bind ADDRESS.*--user NAME.*--password-file FILE.*--cafile FILE")
  stereomap_cli_error(master_bind_needs_serve
    "^stereomap master: --bind requires --serve \\(see --help\\)$"
    master --broker mqtt://127.0.0.1:1 -o unused-master --bind 0.0.0.0)
  add_test(NAME cli.help_fleet_sim_names_its_values COMMAND stereomap help fleet-sim)
  set_tests_properties(cli.help_fleet_sim_names_its_values PROPERTIES LABELS cli FAIL_REGULAR_EXPRESSION "TEXT"
    PASS_REGULAR_EXPRESSION "run PATH.*--broker URL.*--id-prefix PREFIX.*--user NAME")
  add_test(NAME cli.help_run_names_its_values COMMAND stereomap help run)
  set_tests_properties(cli.help_run_names_its_values PROPERTIES LABELS cli FAIL_REGULAR_EXPRESSION "TEXT"
    PASS_REGULAR_EXPRESSION "--publish URL.*--robot-id ID.*--fleet-pose X_MM,Y_MM,THETA_DEG.*--user NAME.*--password-file FILE.*--cafile FILE")
endif()

# The install, find_package(stereomap) from a project outside, and the .deb packages
# (cmake/StereomapInstall.cmake, docs/packaging.md). Release build only: scripts/test.sh runs
# the sanitizer build's unit, cli and fuzz labels, not this one.
add_test(NAME package_install_and_deb
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.sh ${CMAKE_BINARY_DIR}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(package_install_and_deb PROPERTIES LABELS package TIMEOUT 600)
