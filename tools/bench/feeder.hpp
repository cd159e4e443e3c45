#pragma once
/// @file
/// The bench's sensor side: plays a recording folder (docs/formats.md "A recording") to a daemon
/// the way the sensors would: MSOP/DIFOP over UDP at the packet pace of the pcap timestamps,
/// navigation as serial bytes into a pseudo-terminal (nav.gpchc) or as CAN frames in cannelloni
/// datagrams (nav.candump.log), both on one clock; optionally looped (every time shifted by the
/// recording's span) and with faults injected (faults.hpp). Used by `pitseg bench` and by the
/// daemon's integration tests and latency benchmark.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "bench/faults.hpp"

namespace pitseg::bench {

/// A pseudo-terminal: the feeder writes the master, the daemon opens the slave by its path.
/// Raw mode. Throws std::runtime_error when openpty fails.
class Pty {
 public:
  Pty();
  ~Pty();
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  /// Writes every byte (false on an error, e.g. nobody holds the slave any more).
  bool write_all(const std::string& s) const;
  [[nodiscard]] const std::string& slave_path() const noexcept { return slave_path_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

/// A UDP port free right now on 127.0.0.1 (bound to port 0, read back, released).
[[nodiscard]] std::uint16_t free_udp_port();

/// CLOCK_REALTIME / CLOCK_MONOTONIC now, ns.
[[nodiscard]] std::int64_t real_now_ns() noexcept;
[[nodiscard]] std::int64_t mono_now_ns() noexcept;

/// One lidar frame as the feeder sent it.
struct SentFrame {
  std::int64_t stamp_us = 0;       ///< MSOP time of its first packet as sent (loop shift and clock jumps included)
  std::int64_t orig_stamp_us = 0;  ///< the same in the recording (truth frames are keyed by it)
  std::int64_t last_sent_real_ns = 0;  ///< CLOCK_REALTIME when its last packet was handed to the socket
  double t_s = 0.0;                ///< playback time of its last packet (s after the first packet)
  std::uint32_t packets = 0;       ///< MSOP packets of the frame in the recording
  std::uint32_t loop = 0;          ///< pass over the recording (0 first)
};

/// The frames sent so far, shared between the feeder and the bench's reader. Thread-safe.
class FrameLog {
 public:
  void add(const SentFrame& f);
  /// Updates the newest frame's last-packet time.
  void touch_last(std::int64_t real_ns, double t_s);
  /// The frame whose sent stamp is nearest stamp_us within tolerance_us.
  [[nodiscard]] std::optional<SentFrame> find(std::int64_t stamp_us, std::int64_t tolerance_us = 50'000) const;
  [[nodiscard]] std::vector<SentFrame> frames() const;
  [[nodiscard]] std::size_t size() const;
  /// CLOCK_MONOTONIC of the first packet (playback time 0); 0 before the start.
  std::atomic<std::int64_t> start_mono_ns{0};

 private:
  mutable std::mutex m_;
  std::vector<SentFrame> frames_;
  std::map<std::int64_t, std::size_t> by_stamp_;
};

struct FeedConfig {
  std::filesystem::path recording;
  std::string address = "127.0.0.1";   ///< where the daemon's MSOP/DIFOP sockets are
  std::uint16_t msop_port = 6699;
  std::uint16_t difop_port = 7788;
  const Pty* pty = nullptr;            ///< serial nav (nav.gpchc) into this pty
  std::string cannelloni_address = "127.0.0.1";
  std::uint16_t cannelloni_port = 0;   ///< or CAN nav (nav.candump.log) as cannelloni to this port
  double speed = 1.0;                  ///< 1 = real time
  double duration_s = 0.0;             ///< > 0: loop the recording until this much playback time (serial nav only)
  std::vector<FaultSpec> faults;       ///< lidar and nav faults (others are ignored here)
  std::uint64_t seed = 1;              ///< random faults
  FrameLog* log = nullptr;             ///< optional: frames as they are sent
  std::function<void(double t_s)> progress;  ///< optional: called about 10 times per second of playback
};

struct FeedResult {
  std::uint64_t datagrams = 0;   ///< UDP datagrams sent (after faults)
  std::uint64_t send_errors = 0;
  std::uint64_t nav_items = 0;   ///< serial lines / CAN frames sent
  std::uint64_t nav_dropped = 0; ///< by nav-dropout
  std::uint64_t nav_write_errors = 0;
  std::uint64_t frames = 0;      ///< lidar frames started (MSOP psn wraps + 1, over every loop)
  std::uint32_t loops = 0;       ///< passes over the recording begun
  double span_s = 0.0;           ///< one pass (looping: the time shift per pass)
  double played_s = 0.0;         ///< playback time at the end
  LidarFaultCounts lidar_faults;
  std::map<std::int64_t, std::int64_t> last_sent_ns;  ///< sent stamp (µs) -> CLOCK_REALTIME of the frame's last packet
};

/// One pass over the recording's lidar, seconds (its frames x 100 ms): the loop shift.
[[nodiscard]] double recording_span_s(const std::filesystem::path& recording);

/// Plays the recording (once, or looped for duration_s); stop (optional) ends it early. Throws
/// std::runtime_error on unreadable inputs or when looping is asked with CAN nav.
FeedResult feed_recording(const FeedConfig& c, const std::atomic<bool>* stop = nullptr);

}  // namespace pitseg::bench
