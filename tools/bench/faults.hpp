#pragma once
/// @file
/// `pitseg bench` fault injection: what a fault is (parsed from `NAME[:key=value,...]`) and the
/// pure functions that apply one to a lidar datagram or a navigation line. Everything here is
/// deterministic given the seed; no I/O, no clocks.

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pitseg::bench {

/// The faults the bench can inject (docs/bench.md lists them with their parameters).
enum class FaultKind : std::uint8_t {
  kLoss,          ///< lidar packets lost: random share p %, in bursts of `burst` packets
  kReorder,       ///< lidar packets held back by `depth` packets with probability p %
  kDuplicate,     ///< lidar packets sent twice with probability p %
  kCorrupt,       ///< `bytes` random bytes of a packet overwritten, probability p %
  kLidarSilent,   ///< no lidar datagram at all during the window
  kClockJump,     ///< MSOP header time shifted by `offset` seconds during the window
  kNavDropout,    ///< no navigation bytes / CAN frames during the window
  kNavDegrade,    ///< GPCHC status rewritten to fix `fix` (single, dgps, float, dr, none)
  kNavJump,       ///< GPCHC position offset by `east` / `north` metres during the window
  kConsumerStop,  ///< the bench's shared-memory reader stops reading during the window
  kTileMissing,   ///< spawned daemon: the map tile under the route at `at` is removed
};

[[nodiscard]] const char* fault_name(FaultKind k) noexcept;
/// Every kind, in the order the fault suite runs them.
[[nodiscard]] std::span<const FaultKind> all_fault_kinds() noexcept;

/// One fault as given on the command line.
struct FaultSpec {
  FaultKind kind = FaultKind::kLoss;
  double at_s = 5.0;        ///< start, seconds after the first packet was sent
  double for_s = 3.0;       ///< duration, seconds
  double percent = 5.0;     ///< p: probability per packet, %
  int burst = 1;            ///< loss: packets per burst
  int depth = 1;            ///< reorder: packets a held one waits
  int bytes = 8;            ///< corrupt: bytes overwritten per packet
  double offset_s = 10.0;   ///< clock-jump: seconds added to the MSOP time
  double east_m = 5.0;      ///< nav-jump
  double north_m = 0.0;     ///< nav-jump
  std::string fix = "single";  ///< nav-degrade: single | dgps | float | dr | none
  std::string text;         ///< as given (for reports)

  [[nodiscard]] bool active(double t_s) const noexcept { return t_s >= at_s && t_s < at_s + for_s; }
  [[nodiscard]] double end_s() const noexcept { return at_s + for_s; }
  /// Faults on the lidar stream, the nav stream, the reader, the map.
  [[nodiscard]] bool on_lidar() const noexcept;
  [[nodiscard]] bool on_nav() const noexcept;
};

/// Parses `NAME[:key=value[,key=value...]]`; keys: at, for, p, burst, depth, bytes, offset,
/// east, north, fix. Throws std::invalid_argument naming the bad part.
[[nodiscard]] FaultSpec parse_fault(std::string_view text);
/// The default spec of a kind with its window (the fault suite's settings).
[[nodiscard]] FaultSpec default_fault(FaultKind k, double at_s, double for_s);
/// A one-line human description ("loss p=5% burst=10, 5.0..8.0 s").
[[nodiscard]] std::string describe(const FaultSpec& f);

/// A lidar datagram on its way to the daemon.
struct Packet {
  std::vector<std::uint8_t> bytes;
  bool msop = true;  ///< MSOP (else DIFOP)
};

/// What the lidar faults did (counts over the whole run).
struct LidarFaultCounts {
  std::uint64_t dropped = 0;
  std::uint64_t reordered = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t time_shifted = 0;
};

/// Applies the lidar faults of a list to a stream of datagrams. Stateful (held-back packets,
/// bursts in progress), deterministic for a seed. Not thread-safe.
class LidarFaultChain {
 public:
  LidarFaultChain(std::vector<FaultSpec> faults, std::uint64_t seed);
  /// Feeds one datagram at playback time t_s; appends what is to be sent now to out (0, 1 or
  /// more datagrams, in order).
  void process(Packet p, double t_s, std::vector<Packet>& out);
  /// The packets still held back (end of the stream).
  void flush(std::vector<Packet>& out);
  [[nodiscard]] const LidarFaultCounts& counts() const noexcept { return counts_; }

 private:
  struct Held {
    Packet p;
    int wait = 0;
  };
  std::vector<FaultSpec> faults_;
  std::mt19937_64 rng_;
  std::vector<Held> held_;
  int burst_left_ = 0;
  LidarFaultCounts counts_;
};

/// Adds offset_us to the time in an MSOP header (u48 seconds + u32 microseconds, big-endian,
/// bytes 10..19). Returns false (bytes untouched) when it is not an MSOP datagram.
bool shift_msop_time(std::span<std::uint8_t> msop, std::int64_t offset_us) noexcept;
/// The MSOP header time in µs (0 when not MSOP).
[[nodiscard]] std::int64_t msop_time_us(std::span<const std::uint8_t> msop) noexcept;

/// XOR checksum of the bytes between '$' and '*'.
[[nodiscard]] std::uint8_t nmea_checksum(std::string_view body) noexcept;
/// Splits a `$GPCHC,...*hh` line (with or without CR LF) into its fields (header first);
/// empty when the line is not a GPCHC sentence.
[[nodiscard]] std::vector<std::string> split_gpchc(std::string_view line);
/// Joins fields into `$...*HH\r\n` with a fresh checksum.
[[nodiscard]] std::string join_nmea(const std::vector<std::string>& fields);

/// GPCHC rewrites; each returns the line unchanged when it is not a GPCHC sentence.
/// Shifts GPS week / time of week by shift_s (a multiple of 0.01 s).
[[nodiscard]] std::string gpchc_shift_time(const std::string& line, double shift_s);
/// Sets the status field's GNSS nibble for fix ("single" 1, "dgps" 2, "float" 5, "dr": system
/// mode 3 with no position, "none" 0), keeping the INS mode nibble.
[[nodiscard]] std::string gpchc_set_fix(const std::string& line, const std::string& fix);
/// Moves the position by east / north metres (spherical Earth, good to millimetres here).
[[nodiscard]] std::string gpchc_offset_position(const std::string& line, double east_m, double north_m);

/// Applies the nav faults of a list to one serial line at playback time t_s: nullopt = dropped.
[[nodiscard]] std::optional<std::string> apply_nav_faults(const std::vector<FaultSpec>& faults,
                                                          const std::string& line, double t_s);
/// CAN navigation: only dropout applies (true = drop the frame).
[[nodiscard]] bool drop_can_frame(const std::vector<FaultSpec>& faults, double t_s) noexcept;
/// The MSOP time offset the active clock-jump faults add at t_s (µs).
[[nodiscard]] std::int64_t clock_offset_us(const std::vector<FaultSpec>& faults, double t_s) noexcept;

}  // namespace pitseg::bench
