#pragma once
/// @file
/// C++ wrapper of the shared-memory reader C ABI (shm_reader.h): RAII, and buffers that size
/// themselves to the segment.

#include <chrono>
#include <cstdint>
#include <new>
#include <string>
#include <vector>

#include "pitseg/drivers/publish/shm_reader.h"

namespace pitseg::drivers::publish {

/// The C statuses, as a scoped enum.
enum class ShmReadStatus : int {
  kOk = PITSEG_READ_OK,
  kNoNewFrame = PITSEG_READ_NO_NEW_FRAME,
  kStale = PITSEG_READ_STALE,
  kWriterRestarted = PITSEG_READ_WRITER_RESTARTED,
  kNotAvailable = PITSEG_READ_NOT_AVAILABLE,
  kTorn = PITSEG_READ_TORN,
  kBadArgument = PITSEG_READ_BAD_ARGUMENT,
};

[[nodiscard]] inline const char* to_string(ShmReadStatus s) noexcept {
  return pitseg_read_status_name(static_cast<pitseg_read_status>(s));
}

/// One frame copied out of shared memory. The vectors grow to the segment's max_points on the
/// first read (and after a restart with a larger segment); later reads allocate nothing.
struct ShmFrameCopy {
  pitseg_slot_meta meta{};
  std::vector<std::uint8_t> labels;
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> intensity;
  std::vector<std::int32_t> time_us;
  bool with_points = true;  ///< false: labels and metadata only (cheaper)
  [[nodiscard]] std::uint32_t size() const noexcept { return meta.point_count; }
};

/// Not thread-safe: one reader object per thread.
class ShmReader {
 public:
  /// name: the shm_open name ("/pitseg"). A segment that does not exist yet is not an error.
  /// Throws std::bad_alloc.
  explicit ShmReader(const std::string& name,
                     std::chrono::nanoseconds stale_after = std::chrono::milliseconds(500))
      : reader_(pitseg_reader_open(name.c_str(), stale_after.count())) {
    if (reader_ == nullptr) throw std::bad_alloc();
  }
  ~ShmReader() { pitseg_reader_close(reader_); }
  ShmReader(const ShmReader&) = delete;
  ShmReader& operator=(const ShmReader&) = delete;

  /// The newest frame if it is newer than the last one returned (kOk), else why not.
  ShmReadStatus read_latest(ShmFrameCopy& out) {
    const auto attached = static_cast<ShmReadStatus>(pitseg_reader_attach(reader_));
    if (attached != ShmReadStatus::kOk && attached != ShmReadStatus::kWriterRestarted) return attached;
    size_buffers(out);
    if (attached == ShmReadStatus::kWriterRestarted) return attached;
    pitseg_frame_buffers b{};
    b.capacity = static_cast<std::uint32_t>(out.labels.size());
    b.labels = out.labels.data();
    if (out.with_points) {
      b.x = out.x.data();
      b.y = out.y.data();
      b.z = out.z.data();
      b.intensity = out.intensity.data();
      b.time_us = out.time_us.data();
    }
    const auto s = static_cast<ShmReadStatus>(pitseg_reader_read_latest(reader_, &b));
    if (s == ShmReadStatus::kOk) out.meta = b.meta;
    if (s == ShmReadStatus::kWriterRestarted) size_buffers(out);
    return s;
  }

  /// The daemon's status block (kOk or kStale fill it).
  ShmReadStatus read_status(pitseg_status& out) {
    return static_cast<ShmReadStatus>(pitseg_reader_read_status(reader_, &out));
  }

  [[nodiscard]] std::uint64_t epoch() const noexcept { return pitseg_reader_epoch(reader_); }
  [[nodiscard]] std::uint32_t max_points() const noexcept { return pitseg_reader_max_points(reader_); }
  [[nodiscard]] std::uint64_t missed() const noexcept { return pitseg_reader_missed(reader_); }
  [[nodiscard]] std::uint64_t retries() const noexcept { return pitseg_reader_retries(reader_); }

 private:
  void size_buffers(ShmFrameCopy& out) const {
    const std::size_t n = pitseg_reader_max_points(reader_);
    if (out.labels.size() < n) out.labels.resize(n);
    if (out.with_points) {
      if (out.x.size() < n) out.x.resize(n);
      if (out.y.size() < n) out.y.resize(n);
      if (out.z.size() < n) out.z.resize(n);
      if (out.intensity.size() < n) out.intensity.resize(n);
      if (out.time_us.size() < n) out.time_us.resize(n);
    }
  }

  pitseg_reader* reader_;
};

}  // namespace pitseg::drivers::publish
