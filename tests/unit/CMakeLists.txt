pitseg_test(pitseg_unit_drivers
  SOURCES
    rsm1_msop_test.cpp
    rsm1_assembler_test.cpp
    pcap_test.cpp
  DEPS pitseg::pitseg_drivers PkgConfig::PCAP
  LABELS unit)

pitseg_test(pitseg_unit_core
  SOURCES
    core_pose_test.cpp
    core_metrics_test.cpp
    core_off_map_search_test.cpp
    config_rig_test.cpp
    config_map_test.cpp
  DEPS pitseg::pitseg_core pitseg::pitseg_config
  LABELS unit)
target_compile_definitions(pitseg_unit_core PRIVATE PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

pitseg_test(pitseg_unit_core_seg
  SOURCES
    core_map_test.cpp
    core_roi_test.cpp
    core_segmenter_test.cpp
  DEPS pitseg::pitseg_core
  LABELS unit)
pitseg_test(pitseg_unit_cgi610
  SOURCES
    cgi610_sentence_test.cpp
    cgi610_binary_test.cpp
    cgi610_can_test.cpp
    cgi610_stream_test.cpp
    cgi610_alloc_test.cpp
    cgi610_pose_test.cpp
    can_transport_test.cpp
    alloc_counter.cpp
  DEPS pitseg::pitseg_drivers ${GeographicLib_LIBRARIES}
  LABELS unit)

if(TARGET pitseg_tools)
  pitseg_test(pitseg_unit_tools_nav
    SOURCES tools_nav_report_test.cpp
    DEPS pitseg::pitseg_tools
    LABELS unit)
endif()

# The offline tool's engine and, run as a program, the pitseg binary itself.
if(TARGET pitseg_tools)
  pitseg_test(pitseg_unit_tools
    SOURCES
      tools_eval_test.cpp
      tools_obstacles_test.cpp
      tools_cli_test.cpp
    DEPS pitseg::pitseg_tools
    LABELS unit)
  target_compile_definitions(pitseg_unit_tools PRIVATE PITSEG_TOOL_PATH="$<TARGET_FILE:pitseg>")
  add_dependencies(pitseg_unit_tools pitseg)
endif()

# The offline map builder's labelling rules on small synthetic surveys.
if(TARGET pitseg_tools)
  pitseg_test(pitseg_unit_tools_map
    SOURCES tools_map_builder_test.cpp tools_map_io_test.cpp
    DEPS pitseg::pitseg_tools
    LABELS unit)
endif()
# Own executable: it replaces the global operator new/delete to count allocations.
pitseg_test(pitseg_unit_core_fallback
  SOURCES core_fallback_test.cpp
  DEPS pitseg::pitseg_core
  LABELS unit)

# Outputs: wire formats (golden bytes), shared memory, UDP labels.
pitseg_test(pitseg_unit_publish
  SOURCES
    publish_wire_test.cpp
    publish_shm_test.cpp
    publish_udp_test.cpp
  DEPS pitseg::pitseg_drivers Threads::Threads
  LABELS unit threads)
target_compile_definitions(pitseg_unit_publish PRIVATE PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The daemon's configuration and building blocks.
if(TARGET pitseg_daemon)
  pitseg_test(pitseg_unit_daemon
    SOURCES
      daemon_config_test.cpp
      daemon_parts_test.cpp
    DEPS pitseg::pitseg_daemon pitseg::pitseg_config
    LABELS unit threads)
  target_compile_definitions(pitseg_unit_daemon PRIVATE PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

pitseg_test(pitseg_unit_sim
  SOURCES
    sim_scenario_test.cpp
    sim_geometry_test.cpp
    sim_world_test.cpp
    sim_motion_test.cpp
  DEPS pitseg::pitseg_sim
  LABELS unit)
target_compile_definitions(pitseg_unit_sim PRIVATE PITSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# pitseg bench: fault injectors, /proc parsing and report arithmetic as pure functions.
if(TARGET pitseg_bench)
  pitseg_test(pitseg_unit_bench
    SOURCES bench_faults_test.cpp
    DEPS pitseg::pitseg_bench
    LABELS unit)
endif()
