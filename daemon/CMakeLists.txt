find_package(yaml-cpp REQUIRED)

# YAML configuration (rig, map folders, daemon settings), shared by pitsegd and the pitseg tool.
add_library(pitseg_config STATIC config/src/rig_yaml.cpp config/src/map_files.cpp config/src/daemon_config.cpp)
add_library(pitseg::pitseg_config ALIAS pitseg_config)
target_include_directories(pitseg_config PUBLIC config/include)
target_link_libraries(pitseg_config PUBLIC pitseg::pitseg_core PRIVATE yaml-cpp)
pitseg_target_warnings(pitseg_config)

if(PITSEG_BUILD_DAEMON)
  find_package(spdlog REQUIRED)
  find_package(CLI11 REQUIRED)
  pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

  # The daemon as a library (the tests drive it in-process), and pitsegd around it.
  pitseg_library(pitseg_daemon
    SOURCES
      src/core_loop.cpp
      src/counters.cpp
      src/label_folder_sink.cpp
      src/latency_histogram.cpp
      src/lidar_input.cpp
      src/logging.cpp
      src/nav_input.cpp
      src/pipeline.cpp
      src/publisher.cpp
      src/realtime.cpp
      src/shared.cpp
      src/systemd.cpp
      src/wake_event.cpp
    PUBLIC_DEPS pitseg::pitseg_core pitseg::pitseg_drivers pitseg::pitseg_config spdlog::spdlog
    PRIVATE_DEPS Boost::boost Threads::Threads PkgConfig::SYSTEMD)

  add_executable(pitsegd src/main.cpp)
  target_link_libraries(pitsegd PRIVATE pitseg::pitseg_daemon CLI11::CLI11)
  pitseg_target_warnings(pitsegd)
endif()
