# End-to-end: pitsegd as a process on loopback (replay in real time, bench over UDP + pty),
# against `pitseg run` on the same input.
add_executable(pitseg_test_recording make_recording.cpp)
target_link_libraries(pitseg_test_recording PRIVATE pitseg::pitseg_drivers pitseg::pitseg_config)
target_include_directories(pitseg_test_recording PRIVATE ${PITSEG_TESTS_DIR})
pitseg_target_warnings(pitseg_test_recording)
pitseg_relax_test_warnings(pitseg_test_recording)
