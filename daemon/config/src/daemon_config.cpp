#include "pitseg/config/daemon_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace pitseg::config {

const char* to_string(DaemonMode m) noexcept {
  switch (m) {
    case DaemonMode::kLive: return "live";
    case DaemonMode::kReplay: return "replay";
    case DaemonMode::kBench: return "bench";
  }
  return "?";
}

const char* to_string(NavSource s) noexcept {
  switch (s) {
    case NavSource::kNone: return "none";
    case NavSource::kSerial: return "serial";
    case NavSource::kSocketCan: return "socketcan";
    case NavSource::kCannelloni: return "cannelloni";
    case NavSource::kCapture: return "capture";
  }
  return "?";
}

namespace {

// One documented field: how to print it and how to set it from a YAML scalar.
struct Field {
  std::string path;
  std::string doc;
  std::function<std::string(const DaemonConfig&)> get;
  std::function<std::string(DaemonConfig&, const YAML::Node&)> set;  // "" or the problem
};

struct Section {
  std::string path;
  std::string doc;
};

template <typename T>
using Access = T& (*)(DaemonConfig&);

template <typename T>
std::string format_real(T v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

bool needs_quotes(const std::string& s) {
  if (s.empty()) return true;
  if (s.front() == ' ' || s.back() == ' ') return true;
  static const std::string special = ":#{}[],&*!|>'\"%@`";
  if (special.find(s.front()) != std::string::npos || s.front() == '-' || s.front() == '?') return true;
  if (s.find(": ") != std::string::npos || s.find(" #") != std::string::npos) return true;
  static const std::set<std::string> words = {"true", "false", "yes", "no", "on", "off", "null", "~"};
  if (words.count(s) != 0) return true;
  // Things YAML would read as numbers.
  double d = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), d);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string quote(const std::string& s) {
  if (!needs_quotes(s)) return s;
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

Field string_field(std::string path, std::string doc, Access<std::string> acc) {
  return {std::move(path), std::move(doc),
          [acc](const DaemonConfig& c) { return quote(acc(const_cast<DaemonConfig&>(c))); },
          [acc](DaemonConfig& c, const YAML::Node& n) -> std::string {
            if (!n.IsScalar()) return "expected a string";
            acc(c) = n.as<std::string>();
            return "";
          }};
}

Field bool_field(std::string path, std::string doc, Access<bool> acc) {
  return {std::move(path), std::move(doc),
          [acc](const DaemonConfig& c) { return std::string(acc(const_cast<DaemonConfig&>(c)) ? "true" : "false"); },
          [acc](DaemonConfig& c, const YAML::Node& n) -> std::string {
            if (!n.IsScalar()) return "expected true or false";
            const auto s = n.as<std::string>();
            if (s == "true") {
              acc(c) = true;
            } else if (s == "false") {
              acc(c) = false;
            } else {
              return "expected true or false, got '" + s + "'";
            }
            return "";
          }};
}

template <typename T>
Field int_field(std::string path, std::string doc, Access<T> acc, long long lo, long long hi, bool octal = false) {
  return {std::move(path), std::move(doc),
          [acc, octal](const DaemonConfig& c) {
            const auto v = static_cast<long long>(acc(const_cast<DaemonConfig&>(c)));
            if (octal) {
              std::ostringstream o;
              o << "0" << std::oct << v;
              return o.str();
            }
            return std::to_string(v);
          },
          [acc, lo, hi, octal](DaemonConfig& c, const YAML::Node& n) -> std::string {
            const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
            if (!n.IsScalar()) return "expected a whole number " + range;
            const auto s = n.as<std::string>();
            long long v = 0;
            const char* b = s.data();
            const char* e = s.data() + s.size();
            int base = 10;
            if (octal && s.size() > 1 && s[0] == '0' && s[1] != 'x') {
              base = 8;
              b += 1;
            } else if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
              base = 16;
              b += 2;
            }
            const auto r = std::from_chars(b, e, v, base);
            if (r.ec != std::errc() || r.ptr != e) return "expected a whole number " + range + ", got '" + s + "'";
            if (v < lo || v > hi) return "outside " + range + " (got " + s + ")";
            acc(c) = static_cast<T>(v);
            return "";
          }};
}

template <typename T>
Field real_field(std::string path, std::string doc, Access<T> acc, double lo, double hi) {
  return {std::move(path), std::move(doc),
          [acc](const DaemonConfig& c) { return format_real(acc(const_cast<DaemonConfig&>(c))); },
          [acc, lo, hi](DaemonConfig& c, const YAML::Node& n) -> std::string {
            std::ostringstream range;
            range << lo << ".." << hi;
            if (!n.IsScalar()) return "expected a number " + range.str();
            double v = 0;
            try {
              v = n.as<double>();
            } catch (const YAML::Exception&) {
              return "expected a number " + range.str() + ", got '" + n.as<std::string>() + "'";
            }
            if (!std::isfinite(v) || v < lo || v > hi) return "outside " + range.str() + " (got " + n.as<std::string>() + ")";
            acc(c) = static_cast<T>(v);
            return "";
          }};
}

template <typename E>
Field enum_field(std::string path, std::string doc, Access<E> acc, std::vector<std::pair<std::string, E>> names) {
  return {std::move(path), std::move(doc),
          [acc, names](const DaemonConfig& c) {
            const E v = acc(const_cast<DaemonConfig&>(c));
            for (const auto& [k, e] : names) {
              if (e == v) return k;
            }
            return std::string("?");
          },
          [acc, names](DaemonConfig& c, const YAML::Node& n) -> std::string {
            std::string all;
            for (const auto& [k, e] : names) all += (all.empty() ? "" : " | ") + k;
            if (!n.IsScalar()) return "expected one of " + all;
            const auto s = n.as<std::string>();
            for (const auto& [k, e] : names) {
              if (k == s) {
                acc(c) = e;
                return "";
              }
            }
            return "expected one of " + all + ", got '" + s + "'";
          }};
}

Field choice_field(std::string path, std::string doc, Access<std::string> acc, std::vector<std::string> allowed) {
  Field f = string_field(std::move(path), std::move(doc), acc);
  f.set = [acc, allowed](DaemonConfig& c, const YAML::Node& n) -> std::string {
    std::string all;
    for (const auto& k : allowed) all += (all.empty() ? "" : " | ") + k;
    if (!n.IsScalar()) return "expected one of " + all;
    const auto s = n.as<std::string>();
    for (const auto& k : allowed) {
      if (k == s) {
        acc(c) = s;
        return "";
      }
    }
    return "expected one of " + all + ", got '" + s + "'";
  };
  return f;
}

void rt_fields(std::vector<Field>& f, const std::string& name, Access<ThreadRtConfig> acc) {
  const std::string p = "realtime." + name;
  f.push_back({p + ".priority", "SCHED_FIFO priority 1..99 for the " + name + " thread; 0 = normal scheduling",
               [acc](const DaemonConfig& c) { return std::to_string(acc(const_cast<DaemonConfig&>(c)).priority); },
               [acc](DaemonConfig& c, const YAML::Node& n) -> std::string {
                 int v = 0;
                 try {
                   v = n.as<int>();
                 } catch (const YAML::Exception&) {
                   return "expected a whole number 0..99";
                 }
                 if (v < 0 || v > 99) return "outside 0..99 (got " + std::to_string(v) + ")";
                 acc(c).priority = v;
                 return "";
               }});
  f.push_back({p + ".cpu", "pin the " + name + " thread to this CPU; -1 = any",
               [acc](const DaemonConfig& c) { return std::to_string(acc(const_cast<DaemonConfig&>(c)).cpu); },
               [acc](DaemonConfig& c, const YAML::Node& n) -> std::string {
                 int v = 0;
                 try {
                   v = n.as<int>();
                 } catch (const YAML::Exception&) {
                   return "expected a whole number -1..1023";
                 }
                 if (v < -1 || v > 1023) return "outside -1..1023 (got " + std::to_string(v) + ")";
                 acc(c).cpu = v;
                 return "";
               }});
}

const std::vector<Section>& sections() {
  static const std::vector<Section> s = {
      {"lidar", "RS-LiDAR-M1 input: UDP sockets (live, bench) or a pcap (replay)"},
      {"nav", "CGI-610 input"},
      {"replay", "replay mode only"},
      {"core", "the 10 Hz core loop"},
      {"core.segmenter", "segmentation settings (the rest keep the core's defaults, as `pitseg run`)"},
      {"output", "where labels go"},
      {"output.shm", "POSIX shared memory (docs/outputs.md)"},
      {"output.udp", "label datagrams (docs/outputs.md)"},
      {"realtime", "optional real-time setup; each step fails softly with a warning"},
      {"realtime.lidar", ""},
      {"realtime.nav", ""},
      {"realtime.core", ""},
      {"realtime.publish", ""},
      {"log", "logging (stderr; journald priority prefixes under systemd)"},
  };
  return s;
}

const std::vector<Field>& fields() {
  static const std::vector<Field> f = [] {
    std::vector<Field> v;
    using M = DaemonMode;
    using N = NavSource;
    using F = core::NavFix;
    v.push_back(enum_field<M>("mode", "live | replay | bench: where the inputs come from",
                              [](DaemonConfig& c) -> M& { return c.mode; },
                              {{"live", M::kLive}, {"replay", M::kReplay}, {"bench", M::kBench}}));
    v.push_back(string_field("rig", "extrinsics and map origin (format: config/rig.yaml)",
                             [](DaemonConfig& c) -> std::string& { return c.rig; }));
    v.push_back(string_field("map", "prior map folder (pitseg map build); \"\" = none: every frame falls back",
                             [](DaemonConfig& c) -> std::string& { return c.map; }));
    // lidar
    v.push_back(string_field("lidar.bind_address", "live/bench: local address of the MSOP/DIFOP sockets",
                             [](DaemonConfig& c) -> std::string& { return c.lidar.bind_address; }));
    v.push_back(int_field<std::uint16_t>("lidar.msop_port", "point packets (0 = any free port, tests)",
                                         [](DaemonConfig& c) -> std::uint16_t& { return c.lidar.msop_port; }, 0, 65535));
    v.push_back(int_field<std::uint16_t>("lidar.difop_port", "device info packets",
                                         [](DaemonConfig& c) -> std::uint16_t& { return c.lidar.difop_port; }, 0, 65535));
    v.push_back(string_field("lidar.multicast_group", "join this IPv4 group when the sensor sends multicast",
                             [](DaemonConfig& c) -> std::string& { return c.lidar.multicast_group; }));
    v.push_back(string_field("lidar.multicast_interface", "local address for the join (\"\" = any)",
                             [](DaemonConfig& c) -> std::string& { return c.lidar.multicast_interface; }));
    v.push_back(int_field<int>("lidar.receive_buffer_bytes", "SO_RCVBUF request (the kernel may cap it: net.core.rmem_max)",
                               [](DaemonConfig& c) -> int& { return c.lidar.receive_buffer_bytes; }, 0, 1 << 30));
    v.push_back(string_field("lidar.pcap", "replay: the capture (lidar.pcap of a recording)",
                             [](DaemonConfig& c) -> std::string& { return c.lidar.pcap; }));
    // nav
    v.push_back(enum_field<N>("nav.source",
                              "none | serial | socketcan | cannelloni | capture (live: serial, socketcan; "
                              "bench: serial (a pty), cannelloni; replay: capture)",
                              [](DaemonConfig& c) -> N& { return c.nav.source; },
                              {{"none", N::kNone}, {"serial", N::kSerial}, {"socketcan", N::kSocketCan},
                               {"cannelloni", N::kCannelloni}, {"capture", N::kCapture}}));
    v.push_back(string_field("nav.device", "serial: device, udev link or pty path",
                             [](DaemonConfig& c) -> std::string& { return c.nav.device; }));
    v.push_back(int_field<unsigned>("nav.baud", "serial: baud rate (the CGI-610 default is 460800)",
                                    [](DaemonConfig& c) -> unsigned& { return c.nav.baud; }, 50, 4'000'000));
    v.push_back(string_field("nav.can_interface", "socketcan: interface (can0, vcan0)",
                             [](DaemonConfig& c) -> std::string& { return c.nav.can_interface; }));
    v.push_back(string_field("nav.cannelloni_bind", "cannelloni: local address",
                             [](DaemonConfig& c) -> std::string& { return c.nav.cannelloni_bind; }));
    v.push_back(int_field<std::uint16_t>("nav.cannelloni_port", "cannelloni: local UDP port",
                                         [](DaemonConfig& c) -> std::uint16_t& { return c.nav.cannelloni_port; }, 0, 65535));
    v.push_back(string_field("nav.cannelloni_remote", "cannelloni: accept datagrams only from this address (\"\" = any)",
                             [](DaemonConfig& c) -> std::string& { return c.nav.cannelloni_remote; }));
    v.push_back(choice_field("nav.can_protocol", "CAN: v1 | v2, the unit's CAN protocol version",
                             [](DaemonConfig& c) -> std::string& { return c.nav.can_protocol; }, {"v1", "v2"}));
    v.push_back(choice_field("nav.can_byte_order", "CAN: intel | motorola",
                             [](DaemonConfig& c) -> std::string& { return c.nav.can_byte_order; }, {"intel", "motorola"}));
    v.push_back(int_field<std::uint32_t>("nav.can_base_id", "CAN: id of the first message (0x320 = 800)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.nav.can_base_id; }, 0, 0x1FFFFFFF));
    v.push_back(bool_field("nav.can_extended_ids", "CAN: the ids are 29-bit",
                           [](DaemonConfig& c) -> bool& { return c.nav.can_extended_ids; }));
    v.push_back(string_field("nav.capture", "replay: nav.gpchc (raw serial bytes) or nav.candump.log",
                             [](DaemonConfig& c) -> std::string& { return c.nav.capture; }));
    v.push_back(choice_field("nav.capture_format", "replay: auto | serial | candump",
                             [](DaemonConfig& c) -> std::string& { return c.nav.capture_format; },
                             {"auto", "serial", "candump"}));
    // replay
    v.push_back(real_field<double>("replay.speed", "1 = real time, 4 = four times faster (the core period shrinks with it)",
                                   [](DaemonConfig& c) -> double& { return c.replay.speed; }, 0.01, 100.0));
    v.push_back(bool_field("replay.loop", "start again at the end, times shifted by the recording's span (soak tests)",
                           [](DaemonConfig& c) -> bool& { return c.replay.loop; }));
    v.push_back(bool_field("replay.exit_at_end", "stop once the whole recording has been published",
                           [](DaemonConfig& c) -> bool& { return c.replay.exit_at_end; }));
    // core
    v.push_back(int_field<int>("core.period_ms", "deadline grid of the core loop (CLOCK_MONOTONIC, absolute)",
                               [](DaemonConfig& c) -> int& { return c.core.period_ms; }, 10, 10'000));
    v.push_back(bool_field("core.wake_on_frame",
                           "a complete frame wakes the loop at once (low latency); false: frames are taken on the grid only",
                           [](DaemonConfig& c) -> bool& { return c.core.wake_on_frame; }));
    v.push_back(int_field<int>("core.nav_wait_ms", "hold a frame at most this long for nav covering its last point (then extrapolate: NAV_LATE)",
                               [](DaemonConfig& c) -> int& { return c.core.nav_wait_ms; }, 0, 1000));
    v.push_back(int_field<int>("core.deadline_tolerance_ms",
                               "woken for a tick later than this: a deadline miss (so is a frame not segmented within one period)",
                               [](DaemonConfig& c) -> int& { return c.core.deadline_tolerance_ms; }, 1, 10'000));
    v.push_back(int_field<int>("core.sensor_silent_ms", "no lidar frame for this long: SENSOR_SILENT",
                               [](DaemonConfig& c) -> int& { return c.core.sensor_silent_ms; }, 50, 60'000));
    v.push_back(int_field<int>("core.nav_silent_ms", "no nav sample for this long: NAV_SILENT",
                               [](DaemonConfig& c) -> int& { return c.core.nav_silent_ms; }, 50, 60'000));
    v.push_back(int_field<std::uint32_t>("core.frame_pool", "preallocated frames, ~3 MB each (empty pool: the frame is dropped and counted)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.core.frame_pool; }, 3, 64));
    v.push_back(int_field<std::uint32_t>("core.result_pool", "preallocated label buffers between core and publisher",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.core.result_pool; }, 2, 64));
    v.push_back(int_field<std::uint32_t>("core.nav_ring", "nav samples in flight to the core (full: dropped and counted)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.core.nav_ring; }, 16, 1 << 20));
    v.push_back(int_field<std::uint32_t>("core.pose_buffer", "poses kept for interpolation (4096 = 200 s at 20 Hz)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.core.pose_buffer; }, 16, 1 << 20));
    v.push_back(bool_field("core.segmenter.deskew", "each packet at its own pose",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.deskew; }));
    v.push_back(bool_field("core.segmenter.use_roi", "ROI from the map's boundaries",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.use_roi; }));
    v.push_back(bool_field("core.segmenter.use_registration", "register every frame to the map",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.use_registration; }));
    v.push_back(bool_field("core.segmenter.registration_stage2", "registration stage 2 ([tx, ty, yaw] on boundary structure)",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.registration_stage2; }));
    v.push_back(bool_field("core.segmenter.registration_warm_start", "registration also runs from the last good correction when it is 0.5 deg / 0.25 m or more, and again from its own result when it moves that far; the lower stage-2 fit x stage-1 RMS wins",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.registration_warm_start; }));
    v.push_back(bool_field("core.segmenter.use_fallback", "map-free fallback where the map cannot be used (else: unclassified)",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.use_fallback; }));
    v.push_back(enum_field<F>("core.segmenter.min_fix",
                              "worse nav falls back: none | dead-reckoning | single | dgps | rtk-float | rtk-fixed",
                              [](DaemonConfig& c) -> F& { return c.core.segmenter.min_fix; },
                              {{"none", F::kNone}, {"dead-reckoning", F::kDeadReckoning}, {"single", F::kSingle},
                               {"dgps", F::kDgps}, {"rtk-float", F::kRtkFloat}, {"rtk-fixed", F::kRtkFixed}}));
    v.push_back(real_field<float>("core.segmenter.min_coverage", "fraction of valid points on mapped cells needed",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.min_coverage; }, 0.0, 1.0));
    v.push_back(real_field<float>("core.segmenter.fallback_min_uncovered",
                                  "partly off the map: the fallback labels the off-map points from this share of the valid points",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.fallback_min_uncovered; }, 0.0, 1.0));
    v.push_back(real_field<float>("core.segmenter.fallback_reach_quantile",
                                  "partly off the map: the fallback reaches this share of the off-map points (1: all)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.fallback_reach_quantile; }, 0.0, 1.0));
    v.push_back(real_field<float>("core.segmenter.fallback_min_unlabelled",
                                  "off-map points extrapolation leaves unclassified: the fallback labels them from this share of the valid points (0: never)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.fallback_min_unlabelled; }, 0.0, 1.0));
    v.push_back(int_field<int>("core.segmenter.carry_correction_ms",
                               "registration starved of ground points: apply the last good correction up to this old instead of falling back (0: never)",
                               [](DaemonConfig& c) -> int& { return c.core.segmenter.carry_correction_ms; }, 0, 60'000));
    v.push_back(real_field<float>("core.segmenter.continue_sector_deg",
                                  "off-map points past extrapolation's reach: the live scan carries the ground on per azimuth sector this wide (0: off)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.continue_sector_deg; }, 0.0, 10.0));
    v.push_back(real_field<float>("core.segmenter.continue_tolerance_m",
                                  "that carried ground: a point this high above it (plus 2 cm per m of gap) is still ground",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.continue_tolerance_m; }, 0.01, 0.4));
    v.push_back(real_field<float>("core.segmenter.continue_lateral_deg",
                                  "that carried ground: a sector left without it (behind an occluder) takes it from the sectors this many degrees either side (0: off)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.continue_lateral_deg; }, 0.0, 10.0));
    v.push_back(real_field<float>("core.segmenter.background_k", "non-ground beyond k sigma of the cell's ground height",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.background_k; }, 0.5, 50.0));
    v.push_back(bool_field("core.segmenter.frozen", "never update the map's Gaussians online",
                           [](DaemonConfig& c) -> bool& { return c.core.segmenter.frozen; }));
    v.push_back(real_field<float>("core.segmenter.update_rate", "online update rate p per cell and frame (paper eq. 11)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.update_rate; }, 0.0, 1.0));
    v.push_back(real_field<float>("core.segmenter.obstacle_margin_m",
                                  "obstacle completion: only points this far above the threshold mark an obstacle, m",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.obstacle_margin_m; }, 0.0, 2.0));
    v.push_back(real_field<float>("core.segmenter.obstacle_foot_radius_m",
                                  "obstacle feet: a ground point this close under a steep obstacle point is non-ground, m (0: off)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.obstacle_foot_radius_m; }, 0.0, 0.5));
    v.push_back(real_field<float>("core.segmenter.roi_offset_m", "grow (+) or shrink (-) the ROI, m",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.roi_offset_m; }, -20.0, 20.0));
    v.push_back(real_field<float>("core.segmenter.roi_ahead_m", "ROI window ahead of the vehicle, m",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.roi_ahead_m; }, 5.0, 200.0));
    v.push_back(real_field<float>("core.segmenter.roi_behind_m", "ROI window behind the vehicle, m",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.roi_behind_m; }, 0.0, 200.0));
    v.push_back(real_field<float>("core.segmenter.roi_side_m", "ROI window to each side, m",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.roi_side_m; }, 5.0, 200.0));
    v.push_back(real_field<float>("core.segmenter.roi_close_radius_m",
                                  "berm gaps up to about 2x this wide are closed before the flood fill, m (0: off)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.roi_close_radius_m; }, 0.0, 10.0));
    v.push_back(real_field<float>("core.segmenter.roi_blind_radius_m",
                                  "the ROI fill stops at land the map never saw, but not this close to a vehicle on such land (a survey start), m",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.roi_blind_radius_m; }, 0.0, 100.0));
    v.push_back(real_field<float>("core.segmenter.registration_shrink_m",
                                  "registration stage 1 uses the ROI shrunk by this, m (paper: 1.5)",
                                  [](DaemonConfig& c) -> float& { return c.core.segmenter.registration_shrink_m; }, 0.0, 10.0));
    // output
    v.push_back(bool_field("output.shm.enabled", "publish into shared memory",
                           [](DaemonConfig& c) -> bool& { return c.output.shm.enabled; }));
    v.push_back(string_field("output.shm.name", "shm_open name ('/name'; the segment is /dev/shm/name)",
                             [](DaemonConfig& c) -> std::string& { return c.output.shm.name; }));
    v.push_back(int_field<std::uint32_t>("output.shm.slots", "frames kept; a reader has slots x period to copy one",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.output.shm.slots; }, 2, 64));
    v.push_back(int_field<std::uint32_t>("output.shm.max_points", "points per slot (157500 holds a dual-return frame)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.output.shm.max_points; }, 1, 1 << 22));
    v.push_back(int_field<std::uint32_t>("output.shm.mode", "permissions of the segment (octal)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.output.shm.mode; }, 0, 0777, true));
    v.push_back(bool_field("output.udp.enabled", "send label datagrams",
                           [](DaemonConfig& c) -> bool& { return c.output.udp.enabled; }));
    v.push_back(string_field("output.udp.address", "destination IPv4, unicast or multicast (224.0.0.0/4)",
                             [](DaemonConfig& c) -> std::string& { return c.output.udp.address; }));
    v.push_back(int_field<std::uint16_t>("output.udp.port", "destination port",
                                         [](DaemonConfig& c) -> std::uint16_t& { return c.output.udp.port; }, 1, 65535));
    v.push_back(string_field("output.udp.multicast_interface", "local IPv4 for multicast output (\"\" = routing table)",
                             [](DaemonConfig& c) -> std::string& { return c.output.udp.multicast_interface; }));
    v.push_back(int_field<int>("output.udp.ttl", "multicast hops",
                               [](DaemonConfig& c) -> int& { return c.output.udp.ttl; }, 0, 255));
    v.push_back(int_field<std::uint32_t>("output.udp.max_datagram", "UDP payload bytes per datagram, 64..1399 (no IP fragmentation)",
                                         [](DaemonConfig& c) -> std::uint32_t& { return c.output.udp.max_datagram; }, 64, 1399));
    v.push_back(string_field("output.label_folder", "also write NNNNNN.label + frames.csv here (\"\" = off; demo, tests)",
                             [](DaemonConfig& c) -> std::string& { return c.output.label_folder; }));
    v.push_back(int_field<int>("output.status_interval_ms", "status datagrams, the shm status block, systemd STATUS",
                               [](DaemonConfig& c) -> int& { return c.output.status_interval_ms; }, 100, 60'000));
    // realtime
    v.push_back(bool_field("realtime.mlockall", "lock all memory (needs CAP_IPC_LOCK or RLIMIT_MEMLOCK)",
                           [](DaemonConfig& c) -> bool& { return c.realtime.mlockall; }));
    rt_fields(v, "lidar", [](DaemonConfig& c) -> ThreadRtConfig& { return c.realtime.lidar; });
    rt_fields(v, "nav", [](DaemonConfig& c) -> ThreadRtConfig& { return c.realtime.nav; });
    rt_fields(v, "core", [](DaemonConfig& c) -> ThreadRtConfig& { return c.realtime.core; });
    rt_fields(v, "publish", [](DaemonConfig& c) -> ThreadRtConfig& { return c.realtime.publish; });
    // log
    v.push_back(choice_field("log.level", "trace | debug | info | warn | error",
                             [](DaemonConfig& c) -> std::string& { return c.log.level; },
                             {"trace", "debug", "info", "warn", "error"}));
    v.push_back(string_field("log.file", "also log to this file, reopened on SIGHUP (\"\" = stderr only)",
                             [](DaemonConfig& c) -> std::string& { return c.log.file; }));
    v.push_back(int_field<int>("log.fault_interval_s", "repeated faults are counted and summarised at most this often",
                               [](DaemonConfig& c) -> int& { return c.log.fault_interval_s; }, 1, 3600));
    return v;
  }();
  return f;
}

const Field* find_field(const std::string& path) {
  for (const auto& f : fields()) {
    if (f.path == path) return &f;
  }
  return nullptr;
}

bool is_section(const std::string& path) {
  for (const auto& s : sections()) {
    if (s.path == path) return true;
  }
  return false;
}

[[noreturn]] void fail(const std::string& where, const std::string& field, const std::string& what) {
  throw std::runtime_error(where + ": " + field + ": " + what);
}

std::string where(const std::string& name, const YAML::Node& n) {
  return name + ":" + std::to_string(n.IsDefined() ? n.Mark().line + 1 : 0);
}

void walk(const std::string& name, const YAML::Node& map, const std::string& prefix, LoadedConfig& out) {
  if (!map.IsMap()) fail(where(name, map), prefix.empty() ? "(top level)" : prefix, "expected a mapping");
  std::set<std::string> seen;
  for (const auto& kv : map) {
    const auto key = kv.first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (!seen.insert(key).second) fail(where(name, kv.first), path, "given twice");
    if (is_section(path)) {
      if (kv.second.IsNull()) continue;
      walk(name, kv.second, path, out);
      continue;
    }
    const Field* f = find_field(path);
    if (f == nullptr) fail(where(name, kv.first), path, "unknown field");
    if (kv.second.IsNull()) fail(where(name, kv.first), path, "no value (write \"\" for an empty string)");
    const std::string problem = f->set(out.config, kv.second);
    if (!problem.empty()) fail(where(name, kv.second), path, problem);
    out.origin[path] = where(name, kv.second);
  }
}

void apply_override(const std::string& o, LoadedConfig& out) {
  const auto eq = o.find('=');
  if (eq == std::string::npos || eq == 0) fail("--set", o, "expected field.path=value");
  const std::string path = o.substr(0, eq);
  const Field* f = find_field(path);
  if (f == nullptr) fail("--set", path, "unknown field");
  YAML::Node n;
  const std::string value = o.substr(eq + 1);
  try {
    n = value.empty() ? YAML::Node(std::string()) : YAML::Load(value);
  } catch (const YAML::Exception& e) {
    fail("--set", path, e.msg);
  }
  if (n.IsNull()) n = YAML::Node(std::string());
  const std::string problem = f->set(out.config, n);
  if (!problem.empty()) fail("--set", path, problem);
  out.origin[path] = "--set";
}

bool valid_ipv4(const std::string& s) {
  int parts = 0;
  std::size_t i = 0;
  while (i <= s.size()) {
    const std::size_t j = s.find('.', i);
    const std::string p = s.substr(i, j == std::string::npos ? std::string::npos : j - i);
    if (p.empty() || p.size() > 3) return false;
    int v = 0;
    const auto r = std::from_chars(p.data(), p.data() + p.size(), v);
    if (r.ec != std::errc() || r.ptr != p.data() + p.size() || v > 255) return false;
    ++parts;
    if (j == std::string::npos) break;
    i = j + 1;
  }
  return parts == 4;
}

}  // namespace

std::vector<std::string> validate(const LoadedConfig& lc) {
  const DaemonConfig& c = lc.config;
  std::vector<std::string> errors;
  // A problem is reported at the field's own line, else at the line of the field that made it a
  // problem (e.g. `mode: replay` for a missing lidar.pcap), else "(default)".
  auto at = [&](const std::string& field, const std::string& cause) {
    auto it = lc.origin.find(field);
    if (it == lc.origin.end() && !cause.empty()) it = lc.origin.find(cause);
    return it != lc.origin.end() ? it->second : std::string("(default)");
  };
  auto err = [&](const std::string& field, const std::string& what, const std::string& cause = "") {
    errors.push_back(at(field, cause) + ": " + field + ": " + what);
  };
  const NavSource ns = c.nav.source;
  switch (c.mode) {
    case DaemonMode::kReplay:
      if (c.lidar.pcap.empty()) err("lidar.pcap", "replay mode needs the lidar capture (a pcap file)", "mode");
      if (ns != NavSource::kCapture && ns != NavSource::kNone) {
        err("nav.source", std::string("replay mode reads nav from a capture (capture or none), not ") + to_string(ns), "mode");
      }
      break;
    case DaemonMode::kLive:
      if (ns != NavSource::kSerial && ns != NavSource::kSocketCan && ns != NavSource::kNone) {
        err("nav.source", std::string("live mode reads nav from serial or socketcan (or none), not ") + to_string(ns), "mode");
      }
      break;
    case DaemonMode::kBench:
      if (ns != NavSource::kSerial && ns != NavSource::kCannelloni && ns != NavSource::kNone) {
        err("nav.source", std::string("bench mode reads nav from serial (a pty) or cannelloni (or none), not ") + to_string(ns), "mode");
      }
      break;
  }
  if (ns == NavSource::kCapture && c.nav.capture.empty()) err("nav.capture", "nav.source capture needs the capture file", "nav.source");
  if (ns == NavSource::kSerial && c.nav.device.empty()) err("nav.device", "nav.source serial needs a device", "nav.source");
  if (ns == NavSource::kSocketCan && c.nav.can_interface.empty()) err("nav.can_interface", "nav.source socketcan needs an interface", "nav.source");
  if (c.mode != DaemonMode::kReplay) {
    if (!valid_ipv4(c.lidar.bind_address)) err("lidar.bind_address", "not an IPv4 address: '" + c.lidar.bind_address + "'");
    if (c.lidar.msop_port != 0 && c.lidar.msop_port == c.lidar.difop_port) {
      err("lidar.difop_port", "must differ from lidar.msop_port");
    }
  }
  if (!c.lidar.multicast_group.empty() && !valid_ipv4(c.lidar.multicast_group)) {
    err("lidar.multicast_group", "not an IPv4 address: '" + c.lidar.multicast_group + "'");
  }
  if (ns == NavSource::kCannelloni && !valid_ipv4(c.nav.cannelloni_bind)) {
    err("nav.cannelloni_bind", "not an IPv4 address: '" + c.nav.cannelloni_bind + "'");
  }
  if (c.rig.empty()) err("rig", "a rig file is required (extrinsics and map origin)");
  if (c.core.frame_pool < 3) err("core.frame_pool", "at least 3 (one filling, one queued, one in the core)");
  const ShmOutputConfig& shm = c.output.shm;
  if (shm.enabled && (shm.name.size() < 2 || shm.name[0] != '/' || shm.name.find('/', 1) != std::string::npos)) {
    err("output.shm.name", "expected '/name' without further '/', got '" + shm.name + "'");
  }
  if (shm.enabled && shm.max_points < core::kPointsPerFrameSingle) {
    err("output.shm.max_points", "below one single-return frame (" + std::to_string(core::kPointsPerFrameSingle) + ")");
  }
  if (c.output.udp.enabled && !valid_ipv4(c.output.udp.address)) {
    err("output.udp.address", "not an IPv4 address: '" + c.output.udp.address + "'");
  }
  if (!shm.enabled && !c.output.udp.enabled && c.output.label_folder.empty()) {
    err("output.shm.enabled", "no output at all: enable shm or udp, or set output.label_folder");
  }
  return errors;
}

LoadedConfig parse_daemon_config(const std::string& text, const std::string& name,
                                 const std::vector<std::string>& overrides) {
  LoadedConfig out;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (root.IsDefined() && !root.IsNull()) walk(name, root, "", out);
  for (const auto& o : overrides) apply_override(o, out);
  const auto errors = validate(out);
  if (!errors.empty()) {
    std::string all;
    for (const auto& e : errors) all += (all.empty() ? "" : "\n") + e;
    throw std::runtime_error(all);
  }
  return out;
}

LoadedConfig load_daemon_config(const std::string& path, const std::vector<std::string>& overrides) {
  if (path.empty()) return parse_daemon_config("", "(defaults)", overrides);
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open configuration file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_daemon_config(ss.str(), path, overrides);
}

std::string format_daemon_config(const DaemonConfig& c) {
  std::ostringstream o;
  o << "# pitsegd configuration. Every field is optional: one left out keeps the default shown here\n"
       "# (this file is the defaults; `pitsegd --print-config` prints the effective configuration).\n"
       "# Check a file with `pitsegd --check-config --config FILE`; override one field on the command\n"
       "# line with `--set field.path=value`. Relative paths are relative to the working directory.\n";
  auto split = [](const std::string& path) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= path.size(); ++i) {
      if (i == path.size() || path[i] == '.') {
        parts.push_back(path.substr(start, i - start));
        start = i + 1;
      }
    }
    return parts;
  };
  auto section_doc = [](const std::string& path) {
    for (const auto& s : sections()) {
      if (s.path == path) return s.doc;
    }
    return std::string();
  };
  auto pad = [](std::string line) {
    constexpr std::size_t kCommentColumn = 40;
    if (line.size() >= kCommentColumn - 1) return line + "  # ";
    line.resize(kCommentColumn, ' ');
    return line + "# ";
  };
  std::vector<std::string> open;  // section chain of the previous field
  for (const auto& f : fields()) {
    std::vector<std::string> parts = split(f.path);
    const std::string key = parts.back();
    parts.pop_back();
    std::size_t same = 0;
    while (same < parts.size() && same < open.size() && parts[same] == open[same]) ++same;
    std::string level;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      level += (i == 0 ? "" : ".") + parts[i];
      if (i < same) continue;
      if (i == 0) o << "\n";
      const std::string line = std::string(i * 2, ' ') + parts[i] + ":";
      const std::string doc = section_doc(level);
      o << (doc.empty() ? line : pad(line) + doc) << "\n";
    }
    open = parts;
    o << pad(std::string(parts.size() * 2, ' ') + key + ": " + f.get(c)) << f.doc << "\n";
  }
  return o.str();
}

std::vector<std::string> daemon_config_fields() {
  std::vector<std::string> v;
  for (const auto& f : fields()) v.push_back(f.path);
  return v;
}

core::SegmenterConfig to_segmenter_config(const SegmenterSettings& s) {
  core::SegmenterConfig c;
  c.deskew = s.deskew;
  c.use_roi = s.use_roi;
  c.use_registration = s.use_registration;
  c.registration.stage2 = s.registration_stage2;
  c.warm_start = s.registration_warm_start;
  c.use_fallback = s.use_fallback;
  c.min_fix = s.min_fix;
  c.min_coverage = s.min_coverage;
  c.fallback_min_uncovered = s.fallback_min_uncovered;
  c.fallback_reach_quantile = s.fallback_reach_quantile;
  c.fallback_min_unlabelled = s.fallback_min_unlabelled;
  c.continue_sector_deg = s.continue_sector_deg;
  c.carry_correction_us = std::int64_t{s.carry_correction_ms} * 1000;
  c.continue_tolerance = s.continue_tolerance_m;
  c.continue_lateral_deg = s.continue_lateral_deg;
  c.background.k = s.background_k;
  c.background.frozen = s.frozen;
  c.background.update_rate = s.update_rate;
  c.background.obstacle_margin = s.obstacle_margin_m;
  c.background.foot_radius = s.obstacle_foot_radius_m;
  c.roi.offset = s.roi_offset_m;
  c.roi.ahead = s.roi_ahead_m;
  c.roi.behind = s.roi_behind_m;
  c.roi.side = s.roi_side_m;
  c.roi.close_radius = s.roi_close_radius_m;
  c.roi.blind_radius = s.roi_blind_radius_m;
  c.roi.registration_shrink = s.registration_shrink_m;
  return c;
}

}  // namespace pitseg::config
