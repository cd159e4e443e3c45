#pragma once
/// @file
/// Publishes labelled frames into a POSIX shared-memory segment of seqlock slots
/// (publish/wire.h, docs/outputs.md). The writer never waits for a reader.

#include <sys/types.h>

#include <cstdint>
#include <span>
#include <string>

#include "pitseg/drivers/publish/wire.h"

namespace pitseg::drivers::publish {

struct ShmWriterConfig {
  std::string name = "/pitseg";       ///< shm_open name: a leading '/', no other '/'
  std::uint32_t slots = 4;            ///< frames kept; a reader has slots x 100 ms to copy one
  std::uint32_t max_points = 157'500; ///< per-point capacity of a slot (dual return: 157,500)
  mode_t mode = 0644;                 ///< permissions of the segment (readers map it read-only)
};

/// What one frame puts in a slot. Spans shorter than point_count are zero-filled in the slot;
/// meta.seq, meta.point_count, meta.publish_index and the publish times are set by the writer.
struct ShmFrame {
  pitseg_slot_meta meta{};
  std::span<const std::uint8_t> labels;
  std::span<const float> x, y, z;
  std::span<const std::uint8_t> intensity;
  std::span<const std::int32_t> time_us;
};

/// Bytes of a segment with this configuration (header + slots).
[[nodiscard]] std::uint64_t shm_segment_size(std::uint32_t slots, std::uint32_t max_points) noexcept;

/// One writer per segment name. Start-up: an existing segment of that name is marked
/// PITSEG_WRITER_ABANDONED (so readers still attached re-open it) and unlinked, and a fresh one
/// is created with a new writer_epoch. Not thread-safe: one publishing thread calls publish(),
/// heartbeat() and write_status().
class ShmWriter {
 public:
  /// Throws std::runtime_error naming the segment when it cannot be created or mapped, and
  /// std::invalid_argument for a bad name or zero slots/points.
  explicit ShmWriter(const ShmWriterConfig& config);
  /// Marks the segment PITSEG_WRITER_STOPPED and unmaps it (the segment stays for readers).
  ~ShmWriter();
  ShmWriter(const ShmWriter&) = delete;
  ShmWriter& operator=(const ShmWriter&) = delete;

  /// Writes frame into the next slot (round robin), then makes it the latest. Points beyond
  /// max_points are cut (counted in truncated()). Allocates: no. Never blocks.
  void publish(const ShmFrame& frame, std::int64_t publish_real_ns,
               std::int64_t publish_mono_ns) noexcept;
  /// Liveness for readers (STALE when it stops advancing). Allocates: no.
  void heartbeat(std::int64_t mono_ns) noexcept;
  /// The daemon's status block (its own seqlock). Allocates: no.
  void write_status(const pitseg_status& status) noexcept;
  /// Marks the segment stopped now (the destructor does too).
  void mark_stopped() noexcept;

  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  [[nodiscard]] std::uint64_t frames_written() const noexcept { return written_; }
  [[nodiscard]] std::uint64_t truncated() const noexcept { return truncated_; }
  [[nodiscard]] const std::string& name() const noexcept { return config_.name; }
  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }

 private:
  [[nodiscard]] std::uint8_t* slot(std::uint32_t k) const noexcept;

  ShmWriterConfig config_;
  std::uint8_t* base_ = nullptr;
  std::uint64_t size_ = 0;
  pitseg_shm_header* header_ = nullptr;
  std::uint64_t epoch_ = 0;
  std::uint64_t written_ = 0;
  std::uint64_t truncated_ = 0;
  std::uint32_t next_slot_ = 0;
};

/// A unique epoch for a new writer: CLOCK_REALTIME ns at start, made odd-free of collisions with
/// the previous one by the pid in the low bits. Thread-safe.
[[nodiscard]] std::uint64_t make_writer_epoch() noexcept;

}  // namespace pitseg::drivers::publish
