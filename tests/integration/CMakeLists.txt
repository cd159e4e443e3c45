# LABELS threads: sockets, ptys and threads; the TSan step of .ci/run runs this label.
pitseg_test(pitseg_integration_net
  SOURCES udp_source_test.cpp
  DEPS pitseg::pitseg_drivers
  LABELS integration threads)

pitseg_test(pitseg_integration_nav
  SOURCES
    cannelloni_loopback_test.cpp
    serial_pty_test.cpp
  DEPS pitseg::pitseg_drivers
  LABELS integration threads)

# pitseg nav on the real logs and the spec's CAN lines: what the report must say.
if(TARGET pitseg)
  set(_nav_out ${CMAKE_CURRENT_BINARY_DIR}/nav)
  file(MAKE_DIRECTORY ${_nav_out})
  add_test(NAME pitseg_nav.log1
    COMMAND pitseg nav ${PITSEG_TEST_DATA_DIR}/cgi610/cgi610_outdata.txt --no-progress
            --csv ${_nav_out}/log1.csv --png ${_nav_out}/log1.png)
  set_tests_properties(pitseg_nav.log1 PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "GPCHC 4643 .*checksum failures 0, CRC failures 0.*anomalies[^\n]*\n  none\n.*usable 4643 .*rate +20.00 Hz.*gaps +0 .*0x12 x 4643.*start to end 3\\.[3-9][0-9] m horizontal.*wrote 4643 samples.*wrote trajectory")
  add_test(NAME pitseg_nav.log2
    COMMAND pitseg nav ${PITSEG_TEST_DATA_DIR}/cgi610/cgi610_outdata_2.txt --no-progress --png ${_nav_out}/log2.png)
  set_tests_properties(pitseg_nav.log2 PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "GPCHC 634 .*usable 0 .*none/gnss-only +634.*no usable pose")
  add_test(NAME pitseg_nav.can
    COMMAND pitseg nav ${PITSEG_TEST_DATA_DIR}/cgi610/spec_can_intel.log --no-progress)
  set_tests_properties(pitseg_nav.can PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "candump log.*8 CAN frames in 8 lines; 1 epochs, 1 samples.*usable 1 .*single/integrated")
  add_test(NAME pitseg_nav.can_motorola
    COMMAND pitseg nav ${PITSEG_TEST_DATA_DIR}/cgi610/spec_can_intel.log --no-progress --byte-order motorola)
  set_tests_properties(pitseg_nav.can_motorola PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "implausible epochs.*usable 0 .*implausible 1")
endif()

# pitsegd's pipeline in-process on loopback (replay, bench over UDP + pty / cannelloni); the
# threaded test ThreadSanitizer runs.
# The HIL feeder (tools/bench) plays the network inputs.
if(TARGET pitseg_daemon AND TARGET pitseg_bench_feed)
  pitseg_test(pitseg_integration_daemon
    SOURCES daemon_pipeline_test.cpp ${PITSEG_TESTS_DIR}/unit/alloc_counter.cpp
    DEPS pitseg::pitseg_daemon pitseg::pitseg_bench_feed
    LABELS integration threads)
endif()

# pitseg bench against a spawned pitsegd, with faults: the report's counts add up.
if(TARGET pitsegd AND TARGET pitseg_bench)
  pitseg_test(pitseg_integration_bench
    SOURCES bench_run_test.cpp
    DEPS pitseg::pitseg_bench
    LABELS integration threads)
  target_compile_definitions(pitseg_integration_bench PRIVATE PITSEG_DAEMON_PATH="$<TARGET_FILE:pitsegd>")
  add_dependencies(pitseg_integration_bench pitsegd)
endif()

# pitseg sim end to end: recordings decoded by our own drivers, truth checks, determinism.
pitseg_test(pitseg_integration_sim
  SOURCES sim_recording_test.cpp
  DEPS pitseg::pitseg_sim pitseg::pitseg_drivers ${GeographicLib_LIBRARIES}
  LABELS integration)
target_compile_definitions(pitseg_integration_sim PRIVATE PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# pitseg sim on the command line: a short run writes both recordings; a bad file names its line.
if(TARGET pitseg)
  set(_sim_out ${CMAKE_CURRENT_BINARY_DIR}/sim)
  add_test(NAME pitseg_sim.short_run
    COMMAND pitseg sim ${PROJECT_SOURCE_DIR}/config/scenarios/perturbed_nav.yaml
            --rig ${PROJECT_SOURCE_DIR}/config/rig.yaml --out ${_sim_out} --duration 0.3 --no-progress)
  set_tests_properties(pitseg_sim.short_run PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "survey +[^\n]*: 3 frames, [0-9]+ valid points[^\n]*6 nav epochs, 90 CAN frames.*live +[^\n]*: 3 frames")
  add_test(NAME pitseg_map.quality_short_survey
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/map_quality.sh $<TARGET_FILE:pitseg> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/map_quality)
  set_tests_properties(pitseg_map.quality_short_survey PROPERTIES LABELS integration)
  add_test(NAME pitseg_run.config_file
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_config.sh $<TARGET_FILE:pitseg> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/run_config)
  set_tests_properties(pitseg_run.config_file PROPERTIES LABELS integration)
  add_test(NAME pitseg_sim.bad_scenario
    COMMAND pitseg sim ${PITSEG_TEST_DATA_DIR}/sim/bad_scenario.yaml
            --rig ${PROJECT_SOURCE_DIR}/config/rig.yaml --out ${_sim_out}/bad --no-progress)
  set_tests_properties(pitseg_sim.bad_scenario PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "bad_scenario.yaml:8: live.speed_kmh: value 300 outside 0 .. 80")
endif()
