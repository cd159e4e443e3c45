find_package(CLI11 REQUIRED)

add_subdirectory(sim)

# Helpers shared by the subcommands (export writers, reports, pictures).
pitseg_library(pitseg_tools
  SOURCES
    common/birdseye.cpp
    common/evaluate.cpp
    common/obstacles.cpp
    common/export.cpp
    common/nav_loader.cpp
    common/nav_report.cpp
    common/kitti.cpp
    common/label_io.cpp
    common/lidar_replay.cpp
    common/progress.cpp
    common/recording.cpp
    common/trajectory_png.cpp
    map/map_builder.cpp
    map/map_io.cpp
    map/map_score.cpp
  PUBLIC_DEPS pitseg::pitseg_core pitseg::pitseg_drivers pitseg::pitseg_config pitseg::pitseg_sim
  PRIVATE_DEPS ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES} opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(pitseg_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Offline tools mix float storage with double geometry everywhere; promotion is intended there.
target_compile_options(pitseg_tools PRIVATE -Wno-double-promotion)
target_include_directories(pitseg_tools SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# pitseg bench: the HIL bench's feeder, fault injectors, consumer and report (docs/bench.md).
# The feeder and the fault injectors need the drivers only: the daemon's threaded tests use them
# (also under TSan) without the tools' map builder, PCL and OpenCV.
add_library(pitseg_bench_feed STATIC
  bench/faults.cpp
  bench/feeder.cpp)
add_library(pitseg::pitseg_bench_feed ALIAS pitseg_bench_feed)
target_link_libraries(pitseg_bench_feed PUBLIC pitseg::pitseg_drivers)
target_include_directories(pitseg_bench_feed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
pitseg_target_warnings(pitseg_bench_feed)

add_library(pitseg_bench STATIC
  bench/bench.cpp
  bench/daemon_process.cpp
  bench/latency_png.cpp
  bench/monitor.cpp)
add_library(pitseg::pitseg_bench ALIAS pitseg_bench)
target_link_libraries(pitseg_bench PUBLIC pitseg::pitseg_bench_feed pitseg::pitseg_tools pitseg::pitseg_drivers
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(pitseg_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
pitseg_target_warnings(pitseg_bench)

add_executable(pitseg
  pitseg/main.cpp
  pitseg/cmd_bench.cpp
  pitseg/cmd_echo.cpp
  pitseg/cmd_eval.cpp
  pitseg/cmd_fallback.cpp
  pitseg/cmd_lidar.cpp
  pitseg/cmd_map.cpp
  pitseg/cmd_nav.cpp
  pitseg/cmd_run.cpp
  pitseg/cmd_sim.cpp
  pitseg/cmd_view.cpp)
target_link_libraries(pitseg PRIVATE pitseg::pitseg_tools pitseg::pitseg_bench pitseg::pitseg_sim CLI11::CLI11)
pitseg_target_warnings(pitseg)
