cmake_minimum_required(VERSION 3.25)
# C is declared too: PCL pulls in VTK, whose CMake config needs the MPI::MPI_C target.
project(pitseg VERSION 0.1.0 LANGUAGES C CXX)

option(PITSEG_BUILD_TESTS "Build the unit, integration and end-to-end tests" ON)
option(PITSEG_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
option(PITSEG_BUILD_TOOLS "Build the pitseg command-line tool" ON)
option(PITSEG_BUILD_DAEMON "Build pitsegd" ON)
option(PITSEG_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
set(PITSEG_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined or thread")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake" /usr/share/cmake/geographiclib)
include(PitsegTargets)
pitseg_apply_sanitizers()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
find_package(GeographicLib REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL 1.12 REQUIRED COMPONENTS common io filters segmentation)

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(daemon)
if(PITSEG_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(PITSEG_BUILD_TESTS OR PITSEG_BUILD_BENCHMARKS OR PITSEG_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(PitsegPackage)  # install rules + cpack -G DEB
