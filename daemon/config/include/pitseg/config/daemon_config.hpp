#pragma once
/// @file
/// pitsegd's configuration: one struct per part with in-class defaults, read from YAML field by
/// field over those defaults (config/pitsegd.yaml is the defaults, documented; a test says so).
/// Every error names the file, the line and the field.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "pitseg/core/segmenter.hpp"

namespace pitseg::config {

/// Where the inputs come from. Everything after the sources is the same code.
enum class DaemonMode : std::uint8_t {
  kLive,    ///< lidar over UDP, nav over a serial port or SocketCAN
  kReplay,  ///< a pcap and a nav capture, paced in real time (or faster)
  kBench,   ///< lidar over UDP, nav over a serial pty or cannelloni/UDP (the HIL bench)
};

enum class NavSource : std::uint8_t {
  kNone,        ///< no navigation: every frame falls back (flagged NO_NAV)
  kSerial,      ///< serial port or pty: $GPCHC / $GPCHCX / HCINSPVATZCB
  kSocketCan,   ///< SocketCAN interface (live)
  kCannelloni,  ///< CAN frames in cannelloni UDP datagrams (bench)
  kCapture,     ///< replay: a serial capture or a candump log
};

[[nodiscard]] const char* to_string(DaemonMode m) noexcept;
[[nodiscard]] const char* to_string(NavSource s) noexcept;

struct LidarInputConfig {
  std::string bind_address = "0.0.0.0";  ///< live/bench: local address of the MSOP/DIFOP sockets
  std::uint16_t msop_port = 6699;        ///< point packets
  std::uint16_t difop_port = 7788;       ///< device info packets
  std::string multicast_group;           ///< join this group when the sensor sends multicast
  std::string multicast_interface;       ///< local address for the join ("" = any)
  int receive_buffer_bytes = 8 << 20;    ///< SO_RCVBUF request
  std::string pcap;                      ///< replay: the capture (lidar.pcap)
};

struct NavInputConfig {
  NavSource source = NavSource::kSerial;
  std::string device = "/dev/ttyUSB0";   ///< serial: device, udev link or pty path
  unsigned baud = 460800;                ///< serial baud rate
  std::string can_interface = "can0";    ///< socketcan: interface
  std::string cannelloni_bind = "0.0.0.0";  ///< cannelloni: local address
  std::uint16_t cannelloni_port = 20000; ///< cannelloni: local UDP port
  std::string cannelloni_remote;         ///< cannelloni: accept only this sender ("" = any)
  std::string can_protocol = "v2";       ///< CAN: v1 | v2 (CGI-610 CAN protocol version)
  std::string can_byte_order = "intel";  ///< CAN: intel | motorola
  std::uint32_t can_base_id = 0x320;     ///< CAN: id of the first message (0x320 = 800)
  bool can_extended_ids = false;         ///< CAN: 29-bit identifiers
  std::string capture;                   ///< replay: nav.gpchc (serial bytes) or nav.candump.log
  std::string capture_format = "auto";   ///< replay: auto | serial | candump
};

struct ReplayConfig {
  double speed = 1.0;       ///< 1 = real time, 4 = four times faster (the core period shrinks too)
  bool loop = false;        ///< restart at the end with times shifted by the span (soak tests)
  bool exit_at_end = true;  ///< stop once the recording has been published
};

/// The segmentation settings pitsegd exposes; the rest keep core::SegmenterConfig's defaults.
/// Defaults are the core's, so pitsegd labels like `pitseg run` without options.
struct SegmenterSettings {
  bool deskew = core::SegmenterConfig{}.deskew;
  bool use_roi = core::SegmenterConfig{}.use_roi;
  bool use_registration = core::SegmenterConfig{}.use_registration;
  bool registration_stage2 = core::SegmenterConfig{}.registration.stage2;
  bool registration_warm_start = core::SegmenterConfig{}.warm_start;
  bool use_fallback = core::SegmenterConfig{}.use_fallback;
  core::NavFix min_fix = core::SegmenterConfig{}.min_fix;
  float min_coverage = core::SegmenterConfig{}.min_coverage;
  float fallback_min_uncovered = core::SegmenterConfig{}.fallback_min_uncovered;
  float fallback_reach_quantile = core::SegmenterConfig{}.fallback_reach_quantile;
  float fallback_min_unlabelled = core::SegmenterConfig{}.fallback_min_unlabelled;
  float continue_sector_deg = core::SegmenterConfig{}.continue_sector_deg;
  int carry_correction_ms = static_cast<int>(core::SegmenterConfig{}.carry_correction_us / 1000);
  float continue_tolerance_m = core::SegmenterConfig{}.continue_tolerance;
  float continue_lateral_deg = core::SegmenterConfig{}.continue_lateral_deg;
  float background_k = core::SegmenterConfig{}.background.k;
  bool frozen = core::SegmenterConfig{}.background.frozen;
  float update_rate = core::SegmenterConfig{}.background.update_rate;
  float obstacle_margin_m = core::SegmenterConfig{}.background.obstacle_margin;
  float obstacle_foot_radius_m = core::SegmenterConfig{}.background.foot_radius;
  float roi_offset_m = core::SegmenterConfig{}.roi.offset;
  float roi_ahead_m = core::SegmenterConfig{}.roi.ahead;
  float roi_behind_m = core::SegmenterConfig{}.roi.behind;
  float roi_side_m = core::SegmenterConfig{}.roi.side;
  float roi_close_radius_m = core::SegmenterConfig{}.roi.close_radius;
  float roi_blind_radius_m = core::SegmenterConfig{}.roi.blind_radius;
  float registration_shrink_m = core::SegmenterConfig{}.roi.registration_shrink;
};

struct CoreLoopConfig {
  int period_ms = 100;              ///< deadline grid of the 10 Hz loop
  bool wake_on_frame = true;        ///< a complete frame wakes the loop at once (else: grid only)
  int nav_wait_ms = 60;             ///< hold a frame at most this long for nav covering its end
  int deadline_tolerance_ms = 20;   ///< woken for a tick later than this: a miss (also: a frame not done within a period)
  int sensor_silent_ms = 500;       ///< no frame for this long: SENSOR_SILENT
  int nav_silent_ms = 500;          ///< no nav sample for this long: NAV_SILENT
  std::uint32_t frame_pool = 6;     ///< preallocated frames (each ~3 MB)
  std::uint32_t result_pool = 4;    ///< preallocated label buffers between core and publisher
  std::uint32_t nav_ring = 1024;    ///< nav samples in flight to the core
  std::uint32_t pose_buffer = 4096; ///< poses kept for interpolation (200 s at 20 Hz)
  SegmenterSettings segmenter;
};

struct ShmOutputConfig {
  bool enabled = true;
  std::string name = "/pitseg";     ///< shm_open name
  std::uint32_t slots = 4;
  std::uint32_t max_points = 157'500;
  std::uint32_t mode = 0644;        ///< permissions
};

struct UdpOutputConfig {
  bool enabled = true;
  std::string address = "127.0.0.1";  ///< unicast or multicast IPv4
  std::uint16_t port = 7700;
  std::string multicast_interface;
  int ttl = 1;
  std::uint32_t max_datagram = 1392;  ///< UDP payload bytes (< 1400)
};

struct OutputConfig {
  ShmOutputConfig shm;
  UdpOutputConfig udp;
  std::string label_folder;         ///< also write NNNNNN.label + frames.csv here ("" = off)
  int status_interval_ms = 1000;    ///< status datagrams, shm status block, systemd STATUS
};

struct ThreadRtConfig {
  int priority = 0;  ///< SCHED_FIFO priority 1..99; 0 = normal scheduling
  int cpu = -1;      ///< pin to this CPU; -1 = any
};

struct RealtimeConfig {
  bool mlockall = false;  ///< lock all memory (needs CAP_IPC_LOCK or a large RLIMIT_MEMLOCK)
  ThreadRtConfig lidar, nav, core, publish;
};

struct LogConfig {
  std::string level = "info";     ///< trace | debug | info | warn | error
  std::string file;               ///< also log to this file (reopened on SIGHUP); "" = stderr only
  int fault_interval_s = 10;      ///< repeated faults are summarised at most this often
};

struct DaemonConfig {
  DaemonMode mode = DaemonMode::kLive;
  std::string rig = "/etc/pitseg/rig.yaml";
  std::string map;  ///< map folder; "" = no map (every frame falls back, NO_MAP)
  LidarInputConfig lidar;
  NavInputConfig nav;
  ReplayConfig replay;
  CoreLoopConfig core;
  OutputConfig output;
  RealtimeConfig realtime;
  LogConfig log;
};

/// A parsed configuration and where each field came from ("file:line"), for messages.
struct LoadedConfig {
  DaemonConfig config;
  std::map<std::string, std::string> origin;  ///< field path -> "file:line" or "--set"
};

/// Parses YAML text over the defaults, then applies overrides ("field.path=value", YAML scalar
/// syntax). Throws std::runtime_error("<file>:<line>: <field>: <problem>") on a syntax error, an
/// unknown field, a wrong type or a value out of range, and on the cross-field checks of
/// validate() (all of its errors, one per line).
[[nodiscard]] LoadedConfig parse_daemon_config(const std::string& yaml_text, const std::string& name,
                                               const std::vector<std::string>& overrides = {});
/// Same, from a file ("" = the defaults, overrides applied).
[[nodiscard]] LoadedConfig load_daemon_config(const std::string& path,
                                              const std::vector<std::string>& overrides = {});
/// Cross-field checks (mode vs sources, required files named, pools); every error at once, each
/// "<where>: <field>: <problem>".
[[nodiscard]] std::vector<std::string> validate(const LoadedConfig& config);
/// The configuration as documented YAML that parses back to the same values. For the defaults
/// it is exactly config/pitsegd.yaml.
[[nodiscard]] std::string format_daemon_config(const DaemonConfig& config);
/// Every field path, in file order (tests, documentation).
[[nodiscard]] std::vector<std::string> daemon_config_fields();

/// The core settings as the segmenter takes them.
[[nodiscard]] core::SegmenterConfig to_segmenter_config(const SegmenterSettings& s);

}  // namespace pitseg::config
