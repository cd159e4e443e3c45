#pragma once
// The publisher thread: each segmented frame into shared memory, out as UDP datagrams and
// (optionally) into a label folder; then the frame and the result buffer go back to their
// pools. It also composes the status every status interval and keeps the shm heartbeat.

#include <memory>

#include "label_folder_sink.hpp"
#include "pitseg/daemon/latency_histogram.hpp"
#include "pitseg/daemon/pipeline.hpp"
#include "pitseg/drivers/publish/shm_writer.hpp"
#include "pitseg/drivers/publish/udp_labels.hpp"
#include "shared.hpp"

namespace pitseg::daemon::detail {

class Publisher {
 public:
  /// Opens the outputs. Throws naming the segment, address or folder.
  explicit Publisher(Shared& s);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  void run();
  [[nodiscard]] const RunSummary& summary() const noexcept { return summary_; }
  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  [[nodiscard]] std::string description() const;

 private:
  void publish(std::uint32_t result_index) noexcept;
  void compose_status(std::int64_t now, bool final) noexcept;

  Shared& s_;
  std::uint64_t epoch_ = 0;
  std::int64_t reference_offset_us_ = 0;  // the segmenter's (copied: its config allocates)
  std::unique_ptr<drivers::publish::ShmWriter> shm_;
  std::unique_ptr<drivers::publish::UdpLabelPublisher> udp_;
  std::unique_ptr<LabelFolderSink> folder_;
  RunSummary summary_;
  LatencyHistogram interval_latency_;
  LatencyHistogram interval_core_;
  CounterValues last_counters_{};
  std::int64_t last_status_mono_ = 0;
  std::uint64_t published_ = 0;
};

}  // namespace pitseg::daemon::detail
