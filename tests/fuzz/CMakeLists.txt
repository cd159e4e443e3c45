# libFuzzer targets (the fuzz preset: clang, PITSEG_BUILD_FUZZERS=ON) and, in any build with tests,
# a replay of each target's seed corpus and kept crash inputs as an ordinary CTest test.
set(PITSEG_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

if(PITSEG_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PITSEG_BUILD_FUZZERS needs clang (libFuzzer); use the fuzz preset")
endif()

# pitseg_fuzz_target(<name> SOURCES ... DEPS ...): pitseg_fuzz_<name> (libFuzzer) in a fuzz build,
# else pitseg_fuzz_replay_<name>; either way the test fuzz_replay.<name> runs the kept inputs.
function(pitseg_fuzz_target name)
  cmake_parse_arguments(ARG "NO_TRACE_CMP" "" "SOURCES;DEPS" ${ARGN})
  set(inputs ${PITSEG_FUZZ_DIR}/corpus/${name} ${PITSEG_FUZZ_DIR}/regressions/${name})
  set(targets)
  if(PITSEG_BUILD_FUZZERS)
    add_executable(pitseg_fuzz_${name} ${ARG_SOURCES})
    target_link_options(pitseg_fuzz_${name} PRIVATE -fsanitize=fuzzer)
    if(ARG_NO_TRACE_CMP)  # harness loops over whole frames: comparison tracing only costs there
      target_compile_options(pitseg_fuzz_${name} PRIVATE -fno-sanitize-coverage=trace-cmp)
    endif()
    list(APPEND targets pitseg_fuzz_${name})
    # The fuzzer itself runs each kept input once when given files (-runs=0 on folders).
    add_test(NAME fuzz_replay.${name} COMMAND pitseg_fuzz_${name} -runs=0 ${inputs})
  elseif(PITSEG_BUILD_TESTS)
    add_executable(pitseg_fuzz_replay_${name} ${ARG_SOURCES} ${PITSEG_FUZZ_DIR}/replay_main.cpp)
    list(APPEND targets pitseg_fuzz_replay_${name})
    add_test(NAME fuzz_replay.${name} COMMAND pitseg_fuzz_replay_${name} ${inputs})
  endif()
  foreach(t IN LISTS targets)
    target_link_libraries(${t} PRIVATE ${ARG_DEPS})
    target_include_directories(${t} PRIVATE ${PITSEG_TESTS_DIR})
    target_compile_definitions(${t} PRIVATE PITSEG_TEST_DATA_DIR="${PITSEG_TEST_DATA_DIR}")
    pitseg_target_warnings(${t})
    pitseg_relax_test_warnings(${t})
  endforeach()
  set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS "unit;fuzz")
endfunction()

pitseg_fuzz_target(rsm1 NO_TRACE_CMP SOURCES fuzz_rsm1.cpp DEPS pitseg::pitseg_drivers)
pitseg_fuzz_target(net SOURCES fuzz_net.cpp DEPS pitseg::pitseg_drivers)
pitseg_fuzz_target(pcap SOURCES fuzz_pcap.cpp DEPS pitseg::pitseg_drivers)
pitseg_fuzz_target(cgi610_serial SOURCES fuzz_cgi610_serial.cpp DEPS pitseg::pitseg_drivers)
pitseg_fuzz_target(can SOURCES fuzz_can.cpp DEPS pitseg::pitseg_drivers)
pitseg_fuzz_target(cannelloni SOURCES fuzz_cannelloni.cpp DEPS pitseg::pitseg_drivers)
pitseg_fuzz_target(rig_yaml SOURCES fuzz_rig_yaml.cpp DEPS pitseg::pitseg_config)
pitseg_fuzz_target(map_yaml SOURCES fuzz_map_yaml.cpp DEPS pitseg::pitseg_config)
pitseg_fuzz_target(map_tile SOURCES fuzz_map_tile.cpp DEPS pitseg::pitseg_core)
pitseg_fuzz_target(segmenter NO_TRACE_CMP SOURCES fuzz_segmenter.cpp DEPS pitseg::pitseg_core)

if(PITSEG_BUILD_TESTS)
  # Regenerates corpus/ from the tests' data and the spec vectors (not run by CTest).
  add_executable(pitseg_fuzz_make_corpus make_corpus.cpp)
  target_link_libraries(pitseg_fuzz_make_corpus PRIVATE pitseg::pitseg_drivers pitseg::pitseg_config)
  target_include_directories(pitseg_fuzz_make_corpus PRIVATE ${PITSEG_TESTS_DIR})
  target_compile_definitions(pitseg_fuzz_make_corpus PRIVATE
    PITSEG_TEST_DATA_DIR="${PITSEG_TEST_DATA_DIR}" PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  pitseg_target_warnings(pitseg_fuzz_make_corpus)
  pitseg_relax_test_warnings(pitseg_fuzz_make_corpus)
endif()

if(PITSEG_BUILD_FUZZERS)
  # The core is numeric loops over whole frames: tracing every comparison there (for the fuzzer's
  # value profile) triples the cost of a run and finds no magic numbers. Edge coverage stays.
  target_compile_options(pitseg_core PRIVATE -fno-sanitize-coverage=trace-cmp)
endif()
