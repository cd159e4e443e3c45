# End-to-end: pitsegd as a process on loopback (replay in real time, bench over UDP + pty),
# against `pitseg run` on the same input.
add_executable(pitseg_test_recording make_recording.cpp)
target_link_libraries(pitseg_test_recording PRIVATE pitseg::pitseg_drivers pitseg::pitseg_config)
target_include_directories(pitseg_test_recording PRIVATE ${PITSEG_TESTS_DIR})
pitseg_target_warnings(pitseg_test_recording)
pitseg_relax_test_warnings(pitseg_test_recording)

if(TARGET pitsegd AND TARGET pitseg)
  pitseg_test(pitseg_e2e_daemon
    SOURCES daemon_e2e_test.cpp
    DEPS pitseg::pitseg_tools pitseg::pitseg_bench pitseg::pitseg_drivers
    LABELS e2e)
  target_compile_definitions(pitseg_e2e_daemon PRIVATE
    PITSEG_DAEMON_PATH="$<TARGET_FILE:pitsegd>" PITSEG_TOOL_PATH="$<TARGET_FILE:pitseg>"
    PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(pitseg_e2e_daemon pitsegd pitseg)

  # The accelerated soak, short: 20 s at 2x (the 10-minute run is the same script by hand:
  # tests/e2e/soak.sh <build dir> 600 2). Not under sanitizers: ASan's quarantine and shadow
  # memory grow the RSS by design, and a sanitized core does not hold 2x real time.
  if(NOT PITSEG_SANITIZE)
    add_test(NAME pitseg_e2e_soak_short
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak.sh ${CMAKE_BINARY_DIR} 20 2)
    # RUN_SERIAL: "no frame lost at nominal load" — on a 2-core machine, other tests running beside
    # it are not nominal load (a parallel fuzz replay once cost it a skipped frame at 2x).
    set_tests_properties(pitseg_e2e_soak_short PROPERTIES LABELS e2e TIMEOUT 180 RUN_SERIAL TRUE)
  endif()
endif()
