# pitseg_sim: the mine simulator behind `pitseg sim` (world, ray casting, sensor models, writers).
find_package(yaml-cpp REQUIRED)

pitseg_library(pitseg_sim
  SOURCES
    src/semantics.cpp
    src/scenario_yaml.cpp
    src/road_network.cpp
    src/heightfield.cpp
    src/terrain.cpp
    src/primitives.cpp
    src/models.cpp
    src/object_scene.cpp
    src/path.cpp
    src/vehicle_motion.cpp
    src/scan_pattern.cpp
    src/world.cpp
    src/lidar_model.cpp
    src/frame_generator.cpp
    src/nav_model.cpp
    src/nav_writer.cpp
    src/truth_raster.cpp
    src/truth_writer.cpp
    src/simulator.cpp
    src/birdseye.cpp
  PUBLIC_DEPS pitseg::pitseg_core pitseg::pitseg_drivers pitseg::pitseg_config Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp Threads::Threads ${GeographicLib_LIBRARIES} opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(pitseg_sim SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
