find_package(GTest REQUIRED)
include(GoogleTest)

set(PITSEG_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")
set(PITSEG_TESTS_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

# Tests keep -Wall -Wextra -Werror but not the numeric-conversion pedantry of the product code.
function(pitseg_relax_test_warnings target)
  target_compile_options(${target} PRIVATE -Wno-double-promotion -Wno-conversion
                         -Wno-sign-conversion -Wno-old-style-cast)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-useless-cast)
  endif()
endfunction()

# A test executable per folder; every test is registered with CTest.
function(pitseg_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE PITSEG_TEST_DATA_DIR="${PITSEG_TEST_DATA_DIR}")
  target_include_directories(${name} PRIVATE ${PITSEG_TESTS_DIR})
  pitseg_target_warnings(${name})
  pitseg_relax_test_warnings(${name})
  gtest_discover_tests(${name} TEST_LIST ${name}_TESTS DISCOVERY_TIMEOUT 60)
  # Labels are set by a file CTest reads after the discovered list: gtest_discover_tests' own
  # PROPERTIES flattens a list ("unit;threads" would become LABELS unit + a property "threads").
  set(_labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${_labels_file}
       "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${ARG_LABELS}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_labels_file})
endfunction()

if(PITSEG_BUILD_TESTS)
  add_subdirectory(unit)
  add_subdirectory(integration)
  add_subdirectory(e2e)
endif()
if(PITSEG_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PITSEG_BUILD_TESTS OR PITSEG_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The Debian package (cpack -G DEB) of a default build, inspected and extracted into a scratch
# root. Needs the tool built; skipped (77) without dpkg-deb.
if(PITSEG_BUILD_TESTS AND TARGET pitseg AND NOT PITSEG_SANITIZE)
  if(TARGET pitsegd)
    set(_with_daemon with-daemon)
  else()
    set(_with_daemon no-daemon)
  endif()
  add_test(NAME e2e.debian_package
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_VERSION}
            ${_with_daemon})
  set_tests_properties(e2e.debian_package PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 600
                       RUN_SERIAL TRUE)
endif()
