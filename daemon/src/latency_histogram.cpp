#include "pitseg/daemon/latency_histogram.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pitseg::daemon {

void LatencyHistogram::record(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  const auto b = static_cast<std::size_t>(ns / kBucketNs);
  ++buckets_[std::min(b, kBuckets)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
  sum_ns_ += static_cast<double>(ns);
}

void LatencyHistogram::clear() noexcept {
  buckets_.fill(0);
  count_ = 0;
  max_ns_ = 0;
  sum_ns_ = 0.0;
}

void LatencyHistogram::merge(const LatencyHistogram& o) noexcept {
  for (std::size_t i = 0; i < buckets_.size(); ++i) buckets_[i] += o.buckets_[i];
  count_ += o.count_;
  max_ns_ = std::max(max_ns_, o.max_ns_);
  sum_ns_ += o.sum_ns_;
}

double LatencyHistogram::percentile_ms(double p) const noexcept {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBuckets; ++i) {
    seen += buckets_[i];
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      return std::min(static_cast<double>((static_cast<std::int64_t>(i) + 1) * kBucketNs), static_cast<double>(max_ns_)) * 1e-6;
    }
  }
  return max_ms();
}

double LatencyHistogram::mean_ms() const noexcept {
  return count_ == 0 ? 0.0 : sum_ns_ / static_cast<double>(count_) * 1e-6;
}

std::string LatencyHistogram::format_bins(int last_ms) const {
  std::string out;
  const std::size_t per_ms = static_cast<std::size_t>(1'000'000 / kBucketNs);
  std::uint64_t rest = 0;
  char line[96];
  for (std::size_t ms = 0; ms * per_ms < buckets_.size(); ++ms) {
    std::uint64_t n = 0;
    for (std::size_t k = ms * per_ms; k < std::min((ms + 1) * per_ms, buckets_.size()); ++k) n += buckets_[k];
    if (static_cast<int>(ms) >= last_ms) {
      rest += n;
      continue;
    }
    const double share = count_ == 0 ? 0.0 : 100.0 * static_cast<double>(n) / static_cast<double>(count_);
    std::snprintf(line, sizeof(line), "  %3zu-%3zu ms %8llu  %5.1f%%\n", ms, ms + 1,
                  static_cast<unsigned long long>(n), share);
    out += line;
  }
  const double share = count_ == 0 ? 0.0 : 100.0 * static_cast<double>(rest) / static_cast<double>(count_);
  std::snprintf(line, sizeof(line), "  >=%3d ms    %8llu  %5.1f%%\n", last_ms, static_cast<unsigned long long>(rest), share);
  out += line;
  return out;
}

}  // namespace pitseg::daemon
