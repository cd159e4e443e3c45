#pragma once
/// @file
/// candump log lines (`candump -l` / `-L`, read by canplayer; shared/spec/can-bench.md §2):
/// `(<sec>.<frac>) <ifname> <frame>[ <dir>...]`, and a file source that replays them.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pitseg/drivers/can/frame_source.hpp"

namespace pitseg::drivers::can {

/// What one line held.
enum class CandumpLine : std::uint8_t {
  kFrame,        ///< out holds a frame (data, RTR, FD or error frame)
  kComment,      ///< does not start with '(' (canplayer skips these; DROPCOUNT lines too)
  kEmpty,
  kMalformed,    ///< starts with '(' but the stamp, interface, id or data is wrong
  kUnsupported,  ///< a CAN XL frame
};
[[nodiscard]] const char* to_string(CandumpLine l) noexcept;

/// Parses one line (trailing CR/LF allowed). Stamp: 6 (µs) or 9 (ns) fraction digits; ids: 3 hex
/// digits (11 bit) or 8 (29 bit; 0x20000000 set = error frame); data: hex pairs in either case,
/// optional '.' between bytes, optional `_<dlc>` after 8 bytes; `#R[len]` RTR; `##<flags><data>`
/// CAN FD. Trailing tokens (the ` R`/` T` direction) are ignored. Allocates: no. Thread-safe.
[[nodiscard]] CandumpLine parse_candump_line(std::string_view line, CanFrame& out) noexcept;

/// Whether the file at path is a candump log rather than raw serial bytes: most of its first 50
/// lines parse as candump frames (at least as many as hold a '$'). Throws std::runtime_error
/// naming the file when it cannot be opened.
[[nodiscard]] bool looks_like_candump_log(const std::string& path);

/// One line in candump -l format without the newline, e.g.
/// `(1716022857.450000) vcan0 320#0A093AB1D5200000`. ifname "" uses the frame's name, or "can0".
/// nanoseconds = true writes 9 fraction digits (newer can-utils -N); the default 6 is what
/// Debian 12's canplayer reads.
[[nodiscard]] std::string format_candump_line(const CanFrame& frame, std::string_view ifname = {},
                                              bool nanoseconds = false);

/// `vcan0=can7` (canplayer's `<new>=<log>`): frames logged on can7 come out named vcan0.
/// Returns {log name, new name}; nullopt-like empty pair when malformed.
[[nodiscard]] std::pair<std::string, std::string> parse_interface_assignment(std::string_view s);

struct CandumpSourceConfig {
  std::string path;   ///< candump -l log
  double speed = 0.0; ///< pacing: 1.0 = log time, 2.0 = twice as fast, 0 = as fast as possible
  /// {log name, new name} pairs. Empty: every frame passes with its logged name. Otherwise only
  /// frames from listed interfaces pass (canplayer's rule), renamed.
  std::vector<std::pair<std::string, std::string>> interface_map;
};

/// Replays a candump log: the log stamp becomes the frame's stamp_ns. Not thread-safe. Throws
/// std::runtime_error naming the file when it cannot be opened.
class CandumpFileSource final : public CanFrameSource {
 public:
  explicit CandumpFileSource(const CandumpSourceConfig& config);
  ~CandumpFileSource() override;
  CandumpFileSource(const CandumpFileSource&) = delete;
  CandumpFileSource& operator=(const CandumpFileSource&) = delete;

  ReadStatus next(CanFrame& out, std::chrono::milliseconds timeout) override;
  [[nodiscard]] const CanSourceStats& stats() const noexcept override;
  [[nodiscard]] const std::string& error() const noexcept override;
  /// Bytes of the file read so far (for progress bars).
  [[nodiscard]] std::uint64_t bytes_read() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pitseg::drivers::can
