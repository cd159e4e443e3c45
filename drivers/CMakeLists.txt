pitseg_library(pitseg_drivers
  SOURCES
    src/can/bits.cpp
    src/can/candump.cpp
    src/can/cannelloni.cpp
    src/can/socketcan.cpp
    src/cgi610/binary.cpp
    src/cgi610/can_decoder.cpp
    src/cgi610/capture_source.cpp
    src/cgi610/can_encoder.cpp
    src/cgi610/can_layout.cpp
    src/cgi610/encoder.cpp
    src/cgi610/gpchc.cpp
    src/cgi610/nav_sample.cpp
    src/cgi610/nmea.cpp
    src/cgi610/pose_converter.cpp
    src/cgi610/sentence.cpp
    src/cgi610/stream_parser.cpp
    src/net/ipv4.cpp
    src/net/pcap_source.cpp
    src/net/pcap_writer.cpp
    src/net/udp_source.cpp
    src/publish/shm_reader.cpp
    src/publish/shm_writer.cpp
    src/publish/udp_labels.cpp
    src/rsm1/difop.cpp
    src/rsm1/encoder.cpp
    src/rsm1/frame_assembler.cpp
    src/rsm1/msop.cpp
    src/rsm1/receiver.cpp
    src/serial/serial_port.cpp
  PUBLIC_DEPS pitseg::pitseg_core
  PRIVATE_DEPS PkgConfig::PCAP Boost::boost Threads::Threads ${GeographicLib_LIBRARIES} rt)

# The shared-memory reader as a shared library with a C ABI (publish/shm_reader.h), for consumers
# in C or other languages; C++ consumers may use the header-only wrapper publish/shm_reader.hpp
# with either this or pitseg_drivers.
add_library(pitseg_reader SHARED src/publish/shm_reader.cpp)
add_library(pitseg::pitseg_reader ALIAS pitseg_reader)
target_include_directories(pitseg_reader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pitseg_reader PRIVATE rt)
set_target_properties(pitseg_reader PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 1
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
pitseg_target_warnings(pitseg_reader)
