find_package(benchmark REQUIRED)

function(pitseg_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark_main)
  target_include_directories(${name} PRIVATE ${PITSEG_TESTS_DIR})
  pitseg_target_warnings(${name})
  pitseg_relax_test_warnings(${name})
endfunction()

pitseg_benchmark(pitseg_bench_rsm1 SOURCES rsm1_bench.cpp DEPS pitseg::pitseg_drivers)
pitseg_benchmark(pitseg_bench_core SOURCES core_bench.cpp DEPS pitseg::pitseg_core)
add_executable(pitseg_profile_core core_profile.cpp)
target_link_libraries(pitseg_profile_core PRIVATE pitseg::pitseg_core)
target_include_directories(pitseg_profile_core PRIVATE ${PITSEG_TESTS_DIR})
pitseg_target_warnings(pitseg_profile_core)
pitseg_relax_test_warnings(pitseg_profile_core)
# Decoder throughput (sentences/s, frames/s). Not a CTest test: budgets are measured, not asserted.
add_executable(pitseg_bench_nav cgi610_parse_bench.cpp)
target_link_libraries(pitseg_bench_nav PRIVATE pitseg::pitseg_drivers benchmark::benchmark_main)
target_compile_definitions(pitseg_bench_nav PRIVATE PITSEG_TEST_DATA_DIR="${PITSEG_TEST_DATA_DIR}")
pitseg_target_warnings(pitseg_bench_nav)

pitseg_benchmark(pitseg_bench_core_fallback SOURCES core_fallback_bench.cpp DEPS pitseg::pitseg_core)
target_compile_definitions(pitseg_bench_core_fallback PRIVATE PITSEG_TEST_DATA_DIR="${PITSEG_TEST_DATA_DIR}")

# pitsegd's latency budget (last packet -> labels published), measured over loopback as the HIL
# bench plays a recording; reported, not asserted.
if(TARGET pitseg_daemon AND TARGET pitseg_bench_feed)
  add_executable(pitseg_bench_daemon_latency daemon_latency.cpp)
  target_link_libraries(pitseg_bench_daemon_latency PRIVATE pitseg::pitseg_daemon pitseg::pitseg_bench_feed)
  target_include_directories(pitseg_bench_daemon_latency PRIVATE ${PITSEG_TESTS_DIR})
  pitseg_target_warnings(pitseg_bench_daemon_latency)
  pitseg_relax_test_warnings(pitseg_bench_daemon_latency)
endif()
