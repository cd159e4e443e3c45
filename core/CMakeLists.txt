pitseg_library(pitseg_core
  SOURCES
    src/deskew.cpp
    src/fallback.cpp
    src/frame.cpp
    src/metrics.cpp
    src/pose.cpp
    src/rig.cpp
    src/map/tile.cpp
    src/map/prior_map.cpp
    src/roi.cpp
    src/registration.cpp
    src/segmenter.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS ZLIB::ZLIB)
# In the unoptimised sanitizer build the core alone is compiled at -O1: at -O0 its Eigen code took
# ~1 s a frame under ASan, so the real-time daemon tests could not hold 10 Hz; -O1 everywhere
# nearly doubled the sanitizer build's compile time.
if(PITSEG_SANITIZE AND CMAKE_BUILD_TYPE STREQUAL "Debug")
  target_compile_options(pitseg_core PRIVATE -O1)
endif()
# The per-point loops of the core are its hot path: -O3 (vectorisation, more inlining) there only.
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  target_compile_options(pitseg_core PRIVATE -O3)
endif()
