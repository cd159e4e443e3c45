#pragma once
/// @file
/// Builds 10 Hz frames from MSOP packets by sequence number (spec §3, §5).

#include <cstdint>
#include <span>
#include <vector>

#include "pitseg/core/frame.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"

namespace pitseg::drivers::rsm1 {

/// Frame assembly settings.
struct AssemblerConfig {
  std::uint16_t packets_per_frame_single = 630;  ///< psn range in single-return mode
  std::uint16_t packets_per_frame_dual = 1260;   ///< psn range in dual-return mode
  std::uint16_t reorder_window = 10;             ///< late packets within this many are kept
  std::int64_t max_gap_us = 50'000;    ///< a sensor-time gap this long inside a frame closes it
  std::int64_t clock_jump_us = 1'000'000;  ///< a sensor-time jump this large closes the frame
  /// A packet's time may stray this far from where its psn puts it on the frame's timeline
  /// (psn × 100 ms / packets per frame from the latest packet). Farther: the packet breaks the
  /// frame, and the break is believed only when the next packet confirms it (a corrupted psn,
  /// time or mode byte costs that one packet instead of splitting the frame).
  std::int64_t timeline_tolerance_us = 10'000;
  PointFilterConfig filter;            ///< range and angle validity
};

/// Counters since construction. Every dropped or odd packet lands in one of them.
struct AssemblerStats {
  std::uint64_t packets = 0;              ///< packets offered to add()
  std::uint64_t packets_kept = 0;         ///< packets whose points went into a frame
  std::uint64_t bad_psn = 0;              ///< psn 0 or above the mode's maximum: dropped
  std::uint64_t duplicates = 0;           ///< psn already in the open frame: dropped
  std::uint64_t late = 0;                 ///< out of order within the window: kept
  std::uint64_t late_dropped = 0;         ///< belonged to a frame already closed: dropped
  std::uint64_t rewinds = 0;              ///< frame closed by psn going back
  std::uint64_t jumps = 0;                ///< psn went forward by more than the window
  std::uint64_t mode_changes = 0;         ///< return mode changed: frame closed
  std::uint64_t time_gaps = 0;            ///< frame closed by a gap in sensor time
  std::uint64_t clock_jumps = 0;          ///< frame closed by a sensor clock jump
  std::uint64_t time_backwards = 0;       ///< packet time went back by more than 10 ms
  std::uint64_t inconsistent = 0;         ///< off the frame's timeline, not confirmed: dropped
  std::uint64_t frames = 0;               ///< frames delivered to the sink
  std::uint64_t frames_incomplete = 0;    ///< of those, with missing packets
  std::uint64_t frames_no_buffer = 0;     ///< frames dropped: the sink had no free buffer
  std::uint64_t packets_no_buffer = 0;    ///< packets of those frames
  std::uint64_t packets_missing = 0;      ///< sum over delivered frames
  std::uint64_t points_valid = 0;
  std::uint64_t points_no_return = 0;
  std::uint64_t points_out_of_range = 0;
  std::uint64_t points_implausible = 0;
};

/// Supplies empty frames and takes finished ones (a pool in the daemon, a pair offline).
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// An empty frame with capacity >= 157,500 points, or nullptr when none is free (the frame is
  /// then dropped and counted). Must not block.
  virtual core::Frame* acquire_frame() noexcept = 0;
  /// A finished frame; ownership returns to the sink. Must not block.
  virtual void frame_ready(core::Frame& frame) noexcept = 0;
};

/// Outcome of one add().
/// kHeld: the packet breaks the open frame's timeline (psn, time or mode); it is kept aside and
/// its fate decided by the next packet (it opens the next frame, or it is counted inconsistent).
enum class AddResult : std::uint8_t { kKept, kDuplicate, kBadPsn, kLateDropped, kNoBuffer, kHeld };

/// Sequence-number frame assembly. Not thread-safe; one producer. Allocates only in the
/// constructor; add() and flush() never allocate.
class FrameAssembler {
 public:
  FrameAssembler(const AssemblerConfig& config, FrameSink& sink);

  /// Adds one accepted MSOP packet (decode_msop_header() == kOk); host_ns is its receive time.
  AddResult add(std::span<const std::uint8_t> payload, const MsopHeader& header,
                std::int64_t host_ns) noexcept;

  /// Closes and delivers the open frame, if any (end of a recording). A held packet nothing
  /// confirmed is counted inconsistent.
  void flush() noexcept;

  [[nodiscard]] const AssemblerStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const MsopDecoder& decoder() const noexcept { return decoder_; }

 private:
  enum class Fit : std::uint8_t { kSameFrame, kNextFrame, kBreak };

  void open_frame(const MsopHeader& h, std::int64_t host_ns) noexcept;
  void close_frame() noexcept;
  void discard_frame() noexcept;
  AddResult place(std::span<const std::uint8_t> payload, const MsopHeader& h,
                  std::int64_t host_ns) noexcept;
  AddResult accept(std::span<const std::uint8_t> payload, const MsopHeader& h,
                   std::int64_t host_ns) noexcept;
  [[nodiscard]] bool is_straggler(const MsopHeader& h) const noexcept;
  [[nodiscard]] Fit fit(const MsopHeader& h) const noexcept;
  [[nodiscard]] bool follows(const MsopHeader& before, const MsopHeader& h) const noexcept;
  void count_break(const MsopHeader& h) noexcept;

  AssemblerConfig config_;
  FrameSink& sink_;
  MsopDecoder decoder_;
  std::vector<std::uint8_t> received_;  // by psn, 1-based

  bool open_ = false;
  core::Frame* frame_ = nullptr;  // nullptr while open: frame being dropped (no buffer)
  bool dual_ = false;
  std::uint16_t max_psn_ = 0;     // expected packets in the open frame
  std::uint16_t prev_psn_ = 0;    // highest psn in the open frame
  std::uint16_t first_psn_ = 0;
  std::uint32_t received_count_ = 0;
  std::uint32_t late_ = 0;
  std::uint32_t dups_ = 0;
  std::uint32_t valid_ = 0;
  std::int64_t stamp_us_ = 0;     // first packet's sensor time
  std::int64_t last_us_ = 0;      // latest packet's sensor time
  std::int64_t last_point_us_ = 0;
  std::int64_t host_first_ns_ = 0;
  std::int64_t host_last_ns_ = 0;
  std::uint8_t temperature_raw_ = 0;
  std::uint8_t sync_mode_ = 0;
  std::uint8_t wave_mode_ = 0;
  std::uint8_t lidar_type_ = 0;
  std::uint64_t next_sequence_ = 0;
  bool any_frame_yet_ = false;
  bool have_closed_ = false;
  std::int64_t closed_last_us_ = 0;  // last packet time of the latest closed frame
  std::uint16_t closed_max_psn_ = 0;
  // Timeline anchor: the newest in-order packet (kept across the close of a frame).
  bool have_anchor_ = false;
  std::uint16_t anchor_psn_ = 0;
  std::uint16_t anchor_max_psn_ = 0;
  std::uint8_t anchor_wave_ = 0;
  std::int64_t anchor_us_ = 0;
  // A packet off the timeline, waiting for the next one to confirm or refute the break.
  bool held_ = false;
  MsopHeader held_header_;
  std::int64_t held_host_ns_ = 0;
  std::vector<std::uint8_t> held_payload_;  // capacity kMsopLen, allocated once
  std::size_t held_len_ = 0;
  core::Frame* spare_ = nullptr;  // buffer of a discarded one-packet frame, reused first
  AssemblerStats stats_;
};

}  // namespace pitseg::drivers::rsm1
