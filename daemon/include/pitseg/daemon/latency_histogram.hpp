#pragma once
/// @file
/// A fixed-bucket latency histogram: 50 µs buckets up to 200 ms, one overflow bucket.

#include <array>
#include <cstdint>
#include <string>

namespace pitseg::daemon {

/// Not thread-safe (one owner; copy it to share). Allocates: no.
class LatencyHistogram {
 public:
  static constexpr std::int64_t kBucketNs = 50'000;
  static constexpr std::size_t kBuckets = 4000;  // 200 ms

  void record(std::int64_t ns) noexcept;
  void clear() noexcept;
  void merge(const LatencyHistogram& other) noexcept;

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  /// Upper edge of the bucket holding the p-quantile (0..1), ms; 0 when empty. Values in the
  /// overflow bucket report the largest value seen.
  [[nodiscard]] double percentile_ms(double p) const noexcept;
  [[nodiscard]] double max_ms() const noexcept { return static_cast<double>(max_ns_) * 1e-6; }
  [[nodiscard]] double mean_ms() const noexcept;
  /// Counts per 1 ms bin up to last_ms, then the rest, for reports: "0-1 ms  123\n1-2 ms ...".
  [[nodiscard]] std::string format_bins(int last_ms = 20) const;

 private:
  std::array<std::uint32_t, kBuckets + 1> buckets_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  double sum_ns_ = 0.0;
};

}  // namespace pitseg::daemon
