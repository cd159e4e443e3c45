#pragma once
// Writes what the daemon publishes as a label folder (docs/formats.md "Label folder"):
// NNNNNN.label, a frames.csv row per frame (flushed, so an interrupted run leaves a readable
// folder) and NNNNNN.roi.csv. For demos and tests (`pitseg eval`, `pitseg view`); it does file
// I/O on the publisher thread, never on the core thread.

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

namespace pitseg::daemon::detail {

class LabelFolderSink {
 public:
  /// Creates the folder and frames.csv. Throws std::runtime_error naming the path.
  explicit LabelFolderSink(const std::string& dir);
  ~LabelFolderSink();
  LabelFolderSink(const LabelFolderSink&) = delete;
  LabelFolderSink& operator=(const LabelFolderSink&) = delete;

  /// false when a file could not be written (counted by the caller).
  bool write_frame(std::uint64_t frame, std::int64_t stamp_utc_us, std::uint32_t valid_points, bool fallback,
                   const char* registration, std::span<const std::uint8_t> labels) noexcept;
  bool write_roi(std::uint64_t frame, std::span<const float> xy) noexcept;

 private:
  std::string dir_;
  std::FILE* csv_ = nullptr;
};

}  // namespace pitseg::daemon::detail
