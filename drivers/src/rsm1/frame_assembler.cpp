#include "pitseg/drivers/rsm1/frame_assembler.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <utility>

#include "pitseg/drivers/rsm1/wire.hpp"

namespace pitseg::drivers::rsm1 {

namespace {
constexpr std::int64_t kBackwardsToleranceUs = 10'000;
constexpr std::int64_t kFramePeriodUs = 100'000;
}  // namespace

FrameAssembler::FrameAssembler(const AssemblerConfig& config, FrameSink& sink)
    : config_(config),
      sink_(sink),
      decoder_(config.filter),
      received_(std::size_t{std::max(config.packets_per_frame_single,
                                     config.packets_per_frame_dual)} + 1, 0),
      held_payload_(kMsopLen, 0) {}

bool FrameAssembler::is_straggler(const MsopHeader& h) const noexcept {
  // A packet from the tail of the frame that was just closed (reordered across the boundary):
  // the frame it belongs to is gone, so it is dropped rather than starting a bogus frame.
  if (!have_closed_) return false;
  if (open_ && prev_psn_ > config_.reorder_window) return false;
  if (h.psn + config_.reorder_window < closed_max_psn_) return false;
  const std::int64_t since = h.time_us() - closed_last_us_;
  return since < kFramePeriodUs / 5 && since > -kFramePeriodUs / 5;
}

void FrameAssembler::open_frame(const MsopHeader& h, std::int64_t host_ns) noexcept {
  frame_ = spare_ != nullptr ? std::exchange(spare_, nullptr) : sink_.acquire_frame();
  open_ = true;
  dual_ = h.dual();
  max_psn_ = dual_ ? config_.packets_per_frame_dual : config_.packets_per_frame_single;
  std::fill(received_.begin(), received_.end(), std::uint8_t{0});
  prev_psn_ = h.psn;
  first_psn_ = h.psn;
  received_count_ = 0;
  late_ = 0;
  dups_ = 0;
  valid_ = 0;
  stamp_us_ = h.time_us();
  last_us_ = stamp_us_;
  last_point_us_ = stamp_us_;
  host_first_ns_ = host_ns;
  host_last_ns_ = host_ns;
  wave_mode_ = h.wave_mode;
  if (frame_ != nullptr) {
    frame_->resize(std::size_t{max_psn_} * core::kPointsPerPacket);
  } else {
    ++stats_.frames_no_buffer;
  }
}

void FrameAssembler::close_frame() noexcept {
  if (!open_) return;
  open_ = false;
  have_closed_ = true;
  closed_last_us_ = last_us_;
  closed_max_psn_ = max_psn_;
  const std::uint64_t sequence = next_sequence_++;
  const bool first = !any_frame_yet_;
  any_frame_yet_ = true;
  if (frame_ == nullptr) return;
  core::Frame& f = *frame_;
  frame_ = nullptr;
  for (std::uint16_t psn = 1; psn <= max_psn_; ++psn) {
    if (received_[psn] == 0) {
      f.invalidate(std::size_t{psn - 1U} * core::kPointsPerPacket, core::kPointsPerPacket);
    }
  }
  core::FrameMeta& m = f.meta;
  m = core::FrameMeta{};
  m.sequence = sequence;
  m.stamp_utc_us = stamp_us_;
  m.last_point_utc_us = last_point_us_;
  m.host_first_ns = host_first_ns_;
  m.host_last_ns = host_last_ns_;
  m.packets_expected = max_psn_;
  m.packets_received = received_count_;
  m.packets_missing = max_psn_ - received_count_;
  m.packets_late = late_;
  m.packets_duplicate = dups_;
  m.valid_points = valid_;
  MsopHeader mode_header;
  mode_header.wave_mode = wave_mode_;
  mode_header.sync_mode = sync_mode_;
  m.return_mode = mode_header.return_mode();
  m.sync_mode = mode_header.time_sync_mode();
  m.temperature_c = static_cast<std::int16_t>(int{temperature_raw_} - 80);
  m.lidar_type = lidar_type_;
  m.partial_start = first && first_psn_ != 1;
  m.complete = m.packets_missing == 0;
  ++stats_.frames;
  stats_.packets_missing += m.packets_missing;
  if (!m.complete) ++stats_.frames_incomplete;
  sink_.frame_ready(f);
}

// Where the packet sits on the open frame's timeline. Packets of one frame are spread evenly over
// its 100 ms (psn 1 … max): from the anchor (the newest in-order packet) a packet of the same
// frame is expected (psn - anchor) periods later, one of the next frame (psn + max - anchor).
// Reordering, duplicates and loss keep a packet on the timeline; a corrupted psn, time or mode
// byte, a clock jump, a silence or a sensor restart take it off.
FrameAssembler::Fit FrameAssembler::fit(const MsopHeader& h) const noexcept {
  if (!have_anchor_) return Fit::kNextFrame;
  if (h.wave_mode != anchor_wave_) return Fit::kBreak;
  const std::int64_t max = anchor_max_psn_;
  const std::int64_t off_us = h.time_us() - anchor_us_;
  const std::int64_t tol = config_.timeline_tolerance_us;
  const auto expected = [&](std::int64_t psn_steps) { return psn_steps * kFramePeriodUs / max; };
  if (open_ && std::abs(off_us - expected(std::int64_t{h.psn} - anchor_psn_)) <= tol) {
    return Fit::kSameFrame;
  }
  if (std::abs(off_us - expected(std::int64_t{h.psn} + max - anchor_psn_)) <= tol) {
    return Fit::kNextFrame;
  }
  return Fit::kBreak;
}

// Whether h continues the timeline of `before` (the held packet): same mode, and h's time where
// its psn puts it, in the same frame or the next.
bool FrameAssembler::follows(const MsopHeader& before, const MsopHeader& h) const noexcept {
  if (h.wave_mode != before.wave_mode) return false;
  const std::int64_t max =
      before.dual() ? config_.packets_per_frame_dual : config_.packets_per_frame_single;
  const std::int64_t off_us = h.time_us() - before.time_us();
  const std::int64_t steps = std::int64_t{h.psn} - before.psn;
  const std::int64_t tol = config_.timeline_tolerance_us;
  return std::abs(off_us - steps * kFramePeriodUs / max) <= tol ||
         std::abs(off_us - (steps + max) * kFramePeriodUs / max) <= tol;
}

// A confirmed break, by its cause.
void FrameAssembler::count_break(const MsopHeader& h) noexcept {
  if (!have_anchor_) return;
  const std::int64_t dt = h.time_us() - last_us_;
  if (h.wave_mode != anchor_wave_) {
    ++stats_.mode_changes;
  } else if (dt > config_.clock_jump_us || dt < -config_.clock_jump_us) {
    ++stats_.clock_jumps;
  } else if (dt > config_.max_gap_us) {
    ++stats_.time_gaps;
  } else {
    ++stats_.rewinds;  // the sequence restarted off the timeline (a sensor restart)
  }
}

// The open frame holds only the packet that started it, and the timeline moved away from it: that
// packet was the odd one. Its buffer is kept for the next frame; no frame is delivered.
void FrameAssembler::discard_frame() noexcept {
  if (!open_) return;
  open_ = false;
  stats_.inconsistent += received_count_;
  if (frame_ != nullptr) {
    stats_.packets_kept -= received_count_;
    spare_ = frame_;
    frame_ = nullptr;
  } else {
    stats_.packets_no_buffer -= received_count_;
    --stats_.frames_no_buffer;
  }
}

AddResult FrameAssembler::add(std::span<const std::uint8_t> payload, const MsopHeader& h,
                              std::int64_t host_ns) noexcept {
  ++stats_.packets;
  const std::uint16_t mode_max =
      h.dual() ? config_.packets_per_frame_dual : config_.packets_per_frame_single;
  if (h.psn == 0 || h.psn > mode_max) {
    ++stats_.bad_psn;
    return AddResult::kBadPsn;
  }
  if (is_straggler(h)) {
    ++stats_.late_dropped;
    return AddResult::kLateDropped;
  }
  return place(payload, h, host_ns);
}

// Puts a packet where its timeline says: the open frame, the next frame, or aside (held).
AddResult FrameAssembler::place(std::span<const std::uint8_t> payload, const MsopHeader& h,
                                std::int64_t host_ns) noexcept {
  const Fit where = fit(h);
  if (where == Fit::kBreak) {
    if (held_ && follows(held_header_, h)) {
      // Two packets agree on a new timeline: the break is real (clock jump, silence, mode
      // change, restart). The held packet opens the next frame; this one follows it.
      held_ = false;
      count_break(held_header_);
      if (open_ && received_count_ <= 1) {
        discard_frame();
      } else {
        close_frame();
      }
      have_anchor_ = false;
      (void)accept({held_payload_.data(), held_len_}, held_header_, held_host_ns_);
      return place(payload, h, host_ns);
    }
    if (held_) ++stats_.inconsistent;  // the previous odd packet stayed alone
    held_ = true;
    held_header_ = h;
    held_host_ns_ = host_ns;
    held_len_ = std::min(payload.size(), held_payload_.size());
    std::copy_n(payload.begin(), held_len_, held_payload_.begin());
    return AddResult::kHeld;
  }
  if (held_) {
    held_ = false;  // the timeline went on without it: it was corrupt
    ++stats_.inconsistent;
  }
  if (where == Fit::kNextFrame) {
    if (open_) {
      ++stats_.rewinds;
      close_frame();
    }
  } else if (!open_) {
    // On the timeline of the frame that was closed at its last psn: a late packet of it.
    ++stats_.late_dropped;
    return AddResult::kLateDropped;
  } else if (received_[h.psn] != 0) {
    ++stats_.duplicates;
    ++dups_;
    return AddResult::kDuplicate;
  }
  return accept(payload, h, host_ns);
}

// Adds a packet that belongs to the open frame, or opens one with it.
AddResult FrameAssembler::accept(std::span<const std::uint8_t> payload, const MsopHeader& h,
                                 std::int64_t host_ns) noexcept {
  const std::int64_t t = h.time_us();
  if (!open_) {
    open_frame(h, host_ns);
  } else if (t - last_us_ < -kBackwardsToleranceUs) {
    ++stats_.time_backwards;
  }

  if (h.psn < prev_psn_) {
    ++stats_.late;
    ++late_;
  } else {
    if (h.psn > prev_psn_ + config_.reorder_window) ++stats_.jumps;
    prev_psn_ = h.psn;
  }
  if (h.psn == prev_psn_) {  // in order: the new anchor
    have_anchor_ = true;
    anchor_psn_ = h.psn;
    anchor_us_ = t;
    anchor_max_psn_ = max_psn_;
    anchor_wave_ = h.wave_mode;
  }
  received_[h.psn] = 1;
  ++received_count_;
  last_us_ = std::max(last_us_, t);
  host_last_ns_ = host_ns;
  temperature_raw_ = h.temperature_raw;
  sync_mode_ = h.sync_mode;
  lidar_type_ = h.lidar_type;

  AddResult result = AddResult::kKept;
  if (frame_ != nullptr) {
    const std::size_t base = std::size_t{h.psn - 1U} * core::kPointsPerPacket;
    PointsOut out{frame_->x().data() + base,         frame_->y().data() + base,
                  frame_->z().data() + base,         frame_->intensity().data() + base,
                  frame_->time_us().data() + base,   frame_->valid().data() + base,
                  frame_->return_num().data() + base};
    const PointCounts c = decoder_.decode_points(payload, h, stamp_us_, out);
    valid_ += c.valid;
    stats_.points_valid += c.valid;
    stats_.points_no_return += c.no_return;
    stats_.points_out_of_range += c.out_of_range;
    stats_.points_implausible += c.implausible;
    const std::int64_t last_block_us =
        t + payload[kHeaderLen + kBlockLen * (kBlocksPerPacket - 1)];
    last_point_us_ = std::max(last_point_us_, last_block_us);
    ++stats_.packets_kept;
  } else {
    ++stats_.packets_no_buffer;
    result = AddResult::kNoBuffer;
  }

  if (h.psn == max_psn_) close_frame();
  return result;
}

void FrameAssembler::flush() noexcept {
  if (held_) {
    held_ = false;
    ++stats_.inconsistent;
  }
  close_frame();
}

}  // namespace pitseg::drivers::rsm1
