// pitsegd's pipeline in-process over loopback (also the ThreadSanitizer target): a recording
// replayed in real time and the same recording sent as the HIL bench sends it (UDP + pty, UDP +
// cannelloni) give the labels an offline pass gives; every frame is accounted for (published,
// skipped or dropped); shared memory, UDP and the label folder agree; degraded states show; stop
// is prompt.
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <ostream>
#include <thread>

#include "pitseg/daemon/clock.hpp"
#include "pitseg/daemon/pipeline.hpp"
#include "pitseg/drivers/publish/shm_reader.hpp"
#include "pitseg/drivers/publish/udp_labels.hpp"
#include "bench/feeder.hpp"
#include "support/daemon_recording.hpp"
#include "support/offline_reference.hpp"
#include "support/temp_dir.hpp"
#include "unit/alloc_counter.hpp"

namespace pitseg::daemon {
namespace {

namespace fs = std::filesystem;
namespace pub = drivers::publish;
using namespace std::chrono_literals;
using Labels = std::map<std::uint64_t, std::vector<std::uint8_t>>;

Labels offline_labels(const fs::path& rec, const std::string& nav_file) {
  return test::offline_labels(rec, nav_file);  // what `pitseg run` computes (no map here)
}

// Collects what a consumer sees on shared memory and UDP while the pipeline runs.
class Consumers {
 public:
  Consumers(const std::string& shm_name, std::uint16_t& udp_port) : shm_name_(shm_name) {
    pub::UdpReceiverConfig c;
    c.bind_address = "127.0.0.1";
    c.port = 0;
    rx_ = std::make_unique<pub::UdpLabelReceiver>(c);
    udp_port = rx_->port();
    shm_thread_ = std::thread([this] { read_shm(); });
    udp_thread_ = std::thread([this] { read_udp(); });
  }
  ~Consumers() { stop(); }
  void stop() {
    stop_.store(true);
    if (shm_thread_.joinable()) shm_thread_.join();
    if (udp_thread_.joinable()) udp_thread_.join();
  }
  Labels shm, udp;
  std::vector<pitseg_slot_meta> metas;
  std::vector<pitseg_udp_frame_end> ends;
  std::uint64_t udp_incomplete = 0;
  std::uint32_t status_flags_seen = 0;

 private:
  void read_shm() {
    pub::ShmReader r(shm_name_, 2s);
    pub::ShmFrameCopy c;
    while (!stop_.load()) {
      const pub::ShmReadStatus s = r.read_latest(c);
      if (s == pub::ShmReadStatus::kOk) {
        shm[c.meta.frame_sequence].assign(c.labels.begin(), c.labels.begin() + c.size());
        metas.push_back(c.meta);
      } else {
        std::this_thread::sleep_for(1ms);
      }
      pitseg_status st{};
      if (r.read_status(st) == pub::ShmReadStatus::kOk) status_flags_seen |= st.flags;
    }
  }
  void read_udp() {
    while (!stop_.load()) {
      rx_->poll(20, [this](const pub::ReceivedFrame& f) {
        if (!f.complete) {
          ++udp_incomplete;
          return;
        }
        udp[f.frame_sequence].assign(f.labels.begin(), f.labels.end());
        ends.push_back(f.end);
      });
    }
  }
  std::string shm_name_;
  std::unique_ptr<pub::UdpLabelReceiver> rx_;
  std::atomic<bool> stop_{false};
  std::thread shm_thread_, udp_thread_;
};

std::string shm_name(const char* what) { return "/pitseg_it_" + std::to_string(getpid()) + "_" + what; }

config::DaemonConfig base_config(const fs::path& rec, const std::string& shm, std::uint16_t udp_port) {
  config::DaemonConfig c;
  c.rig = (rec / "rig.yaml").string();
  c.output.shm.name = shm;
  c.output.udp.port = udp_port;
  c.output.status_interval_ms = 200;
  return c;
}

// Runs until the replay is published (or timeout), then stops.
void run_to_end(Pipeline& p, std::chrono::seconds timeout) {
  p.start();
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!p.finished() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  p.request_stop();
  p.join();
}

void expect_accounted(const CounterValues& c, std::uint64_t frames_in_recording) {
  EXPECT_EQ(value(c, Ctr::kFramesReceived), frames_in_recording);
  EXPECT_EQ(value(c, Ctr::kFramesReceived),
            value(c, Ctr::kFramesPublished) + value(c, Ctr::kFramesSkipped) + value(c, Ctr::kFramesDropped));
  EXPECT_GT(value(c, Ctr::kFramesPublished), 0U);
  std::printf("[ accounted ] received %llu = published %llu + skipped %llu + dropped %llu; deadline misses %llu\n",
              static_cast<unsigned long long>(value(c, Ctr::kFramesReceived)),
              static_cast<unsigned long long>(value(c, Ctr::kFramesPublished)),
              static_cast<unsigned long long>(value(c, Ctr::kFramesSkipped)),
              static_cast<unsigned long long>(value(c, Ctr::kFramesDropped)),
              static_cast<unsigned long long>(value(c, Ctr::kDeadlineMisses)));
}

// Every frame a consumer got equals the offline labels of that frame.
void expect_same_labels(const Labels& got, const Labels& ref, const char* what) {
  std::size_t same = 0;
  for (const auto& [seq, labels] : got) {
    const auto it = ref.find(seq);
    ASSERT_NE(it, ref.end()) << what << ": frame " << seq << " is not in the recording";
    EXPECT_EQ(labels, it->second) << what << ": frame " << seq << " differs from the offline labels";
    if (labels == it->second) ++same;
  }
  std::printf("[ labels ] %s: %zu of %zu frames identical to the offline pass\n", what, same, got.size());
}

TEST(DaemonPipeline, ReplayInRealTimeMatchesOfflineOnEveryOutput) {
  test::TempDir dir("pipeline_replay");
  test::RecordingSpec spec;
  spec.frames = 20;
  spec.nav_lead_s = 0.3;
  (void)test::write_recording(dir / "rec", spec);
  const Labels ref = offline_labels(dir / "rec", "nav.gpchc");
  ASSERT_EQ(ref.size(), 20U);
  const std::string shm = shm_name("replay");
  std::uint16_t port = 0;
  auto consumers = std::make_unique<Consumers>(shm, port);
  config::DaemonConfig c = base_config(dir / "rec", shm, port);
  c.mode = config::DaemonMode::kReplay;
  c.lidar.pcap = (dir / "rec" / "lidar.pcap").string();
  c.nav.source = config::NavSource::kCapture;
  c.nav.capture = (dir / "rec" / "nav.gpchc").string();
  c.output.label_folder = (dir / "labels").string();
  Pipeline p(c);
  EXPECT_NE(p.describe().find("lidar replay"), std::string::npos);
  run_to_end(p, 60s);
  std::this_thread::sleep_for(100ms);
  consumers->stop();
  const CounterValues counters = p.counters();
  expect_accounted(counters, 20);
  const std::uint64_t published = value(counters, Ctr::kFramesPublished);
  EXPECT_EQ(consumers->udp.size(), published);  // loopback: every frame's datagrams arrive
  EXPECT_EQ(consumers->udp_incomplete, 0U);
  expect_same_labels(consumers->udp, ref, "UDP");
  expect_same_labels(consumers->shm, ref, "shared memory");
  EXPECT_GT(consumers->shm.size(), 0U);
  // The label folder sink: same labels, one frames.csv row per frame (the tools read it: e2e).
  const Labels files = test::read_label_folder(dir / "labels");
  EXPECT_EQ(files.size(), published);
  std::ifstream csv(dir / "labels" / "frames.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header, "frame,stamp_utc_us,points,valid_points,fallback,registration");
  std::size_t rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_EQ(rows, published);
  expect_same_labels(files, ref, "label folder");
  // Metadata as published: no map, so every frame fell back and says so.
  for (const auto& m : consumers->metas) {
    EXPECT_EQ(m.point_count, 78'750U);
    EXPECT_EQ(m.packets_missing, 0U);
    EXPECT_NE(m.flags & PITSEG_FLAG_NO_MAP, 0U);
    EXPECT_NE(m.flags & PITSEG_FLAG_FALLBACK, 0U);
    EXPECT_EQ(m.flags & PITSEG_FLAG_NO_NAV, 0U);
    EXPECT_GT(m.publish_real_ns, m.host_last_real_ns);
  }
  EXPECT_NE(consumers->status_flags_seen & PITSEG_FLAG_NO_MAP, 0U);
  const RunSummary& s = p.summary();
  EXPECT_EQ(s.latency.count(), published);
  std::printf("[ latency ] last packet -> published: p50 %.2f p99 %.2f max %.2f ms (n %llu)\n",
              s.latency.percentile_ms(0.5), s.latency.percentile_ms(0.99), s.latency.max_ms(),
              static_cast<unsigned long long>(s.latency.count()));
}

struct BenchCase {
  const char* name;
  bool can;
};
// A stable printed value: CTest's test names include it (gtest's default prints the raw bytes,
// pointer included, so the names changed with every build).
[[maybe_unused]] void PrintTo(const BenchCase& c, std::ostream* os) { *os << c.name; }

class DaemonBench : public ::testing::TestWithParam<BenchCase> {};

TEST_P(DaemonBench, NetworkInputsGiveTheReplayLabels) {
  const BenchCase bc = GetParam();
  test::TempDir dir(std::string("pipeline_bench_") + bc.name);
  test::RecordingSpec spec;
  spec.frames = 15;
  spec.nav_lead_s = 0.3;
  spec.with_can = bc.can;
  (void)test::write_recording(dir / "rec", spec);
  const Labels ref = offline_labels(dir / "rec", bc.can ? "nav.candump.log" : "nav.gpchc");
  const std::string shm = shm_name(bc.name);
  std::uint16_t port = 0;
  auto consumers = std::make_unique<Consumers>(shm, port);
  config::DaemonConfig c = base_config(dir / "rec", shm, port);
  c.mode = config::DaemonMode::kBench;
  c.lidar.bind_address = "127.0.0.1";
  c.lidar.msop_port = bench::free_udp_port();
  c.lidar.difop_port = bench::free_udp_port();
  std::unique_ptr<bench::Pty> pty;
  bench::FeedConfig feed;
  feed.recording = dir / "rec";
  feed.msop_port = c.lidar.msop_port;
  feed.difop_port = c.lidar.difop_port;
#if defined(__SANITIZE_THREAD__)
  // Under ThreadSanitizer every thread runs several times slower: at 10 Hz the core (a fallback
  // frame) falls behind and, on a 2-core machine running another test beside it, the receive
  // thread was once starved long enough for the kernel to drop 544 datagrams. Half speed keeps
  // what this test checks (every datagram arrives, labels as offline) a property of the code.
  feed.speed = 0.5;
#endif
  if (bc.can) {
    c.nav.source = config::NavSource::kCannelloni;
    c.nav.cannelloni_bind = "127.0.0.1";
    c.nav.cannelloni_port = bench::free_udp_port();
    feed.cannelloni_port = c.nav.cannelloni_port;
  } else {
    pty = std::make_unique<bench::Pty>();
    c.nav.source = config::NavSource::kSerial;
    c.nav.device = pty->slave_path();
    feed.pty = pty.get();
  }
  Pipeline p(c);
  p.start();
  std::this_thread::sleep_for(100ms);
  const bench::FeedResult fed = bench::feed_recording(feed);
  std::this_thread::sleep_for(std::chrono::duration<double>(0.5 / feed.speed));  // the last frame through the core
  p.request_stop();
  p.join();
  consumers->stop();
  EXPECT_EQ(fed.frames, 15U);
  const CounterValues counters = p.counters();
  expect_accounted(counters, 15);
  EXPECT_EQ(value(counters, Ctr::kPacketsMissing), 0U);
  EXPECT_GT(value(counters, Ctr::kNavSamples), 20U);
  expect_same_labels(consumers->udp, ref, bc.can ? "bench cannelloni, UDP" : "bench pty, UDP");
  expect_same_labels(consumers->shm, ref, bc.can ? "bench cannelloni, shm" : "bench pty, shm");
  EXPECT_EQ(consumers->udp.size(), value(counters, Ctr::kFramesPublished));
}

INSTANTIATE_TEST_SUITE_P(Inputs, DaemonBench, ::testing::Values(BenchCase{"pty", false}, BenchCase{"cannelloni", true}),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(DaemonPipeline, DegradedStatesShowInEveryOutput) {
  test::TempDir dir("pipeline_degraded");
  test::RecordingSpec spec;
  spec.frames = 8;
  (void)test::write_recording(dir / "rec", spec);
  // Bench mode with a silent sensor and a silent nav pty: SENSOR_SILENT and NAV_SILENT.
  {
    const std::string shm = shm_name("silent");
    std::uint16_t port = 0;
    auto consumers = std::make_unique<Consumers>(shm, port);
    bench::Pty pty;
    config::DaemonConfig c = base_config(dir / "rec", shm, port);
    c.mode = config::DaemonMode::kBench;
    c.lidar.bind_address = "127.0.0.1";
    c.lidar.msop_port = bench::free_udp_port();
    c.lidar.difop_port = bench::free_udp_port();
    c.nav.device = pty.slave_path();
    c.core.sensor_silent_ms = 200;
    c.core.nav_silent_ms = 200;
    Pipeline p(c);
    p.start();
    std::this_thread::sleep_for(900ms);
    const pitseg_status st = p.status();
    p.request_stop();
    p.join();
    consumers->stop();
    EXPECT_NE(st.flags & PITSEG_FLAG_SENSOR_SILENT, 0U) << format_flags(st.flags);
    EXPECT_NE(st.flags & PITSEG_FLAG_NAV_SILENT, 0U) << format_flags(st.flags);
    EXPECT_NE(consumers->status_flags_seen & PITSEG_FLAG_SENSOR_SILENT, 0U);
    EXPECT_EQ(st.mode, PITSEG_MODE_BENCH);
    EXPECT_FALSE(p.published_any());
  }
  // Replay without nav: every frame NO_NAV + FALLBACK, in shared memory and on UDP.
  {
    const std::string shm = shm_name("nonav");
    std::uint16_t port = 0;
    auto consumers = std::make_unique<Consumers>(shm, port);
    config::DaemonConfig c = base_config(dir / "rec", shm, port);
    c.mode = config::DaemonMode::kReplay;
    c.replay.speed = 4.0;
    c.lidar.pcap = (dir / "rec" / "lidar.pcap").string();
    c.nav.source = config::NavSource::kNone;
    Pipeline p(c);
    run_to_end(p, 30s);
    std::this_thread::sleep_for(100ms);
    consumers->stop();
    ASSERT_FALSE(consumers->ends.empty());
    for (const auto& e : consumers->ends) {
      EXPECT_NE(e.flags & PITSEG_FLAG_NO_NAV, 0U);
      EXPECT_NE(e.flags & PITSEG_FLAG_FALLBACK, 0U);
      EXPECT_EQ(e.fallback_reason, static_cast<std::uint8_t>(core::FallbackReason::kNoNav));
    }
    for (const auto& m : consumers->metas) EXPECT_NE(m.flags & PITSEG_FLAG_NO_NAV, 0U);
    EXPECT_NE(consumers->status_flags_seen & PITSEG_FLAG_NO_NAV, 0U);
  }
}

// Steady state: between the 5th and the 15th published frame no thread of the pipeline allocates
// (lidar decode and assembly, nav parsing, the core, shared memory, UDP, status).
TEST(DaemonPipeline, SteadyStateAllocatesNothingPerFrame) {
#if defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "under ThreadSanitizer the core is several times slower than the 10 Hz this test "
                  "needs (frames are skipped, not published); the default and ASan builds count";
#endif
  test::TempDir dir("pipeline_alloc");
  test::RecordingSpec spec;
  spec.frames = 20;
  spec.nav_lead_s = 0.2;
  (void)test::write_recording(dir / "rec", spec);
  config::DaemonConfig c = base_config(dir / "rec", shm_name("alloc"), bench::free_udp_port());
  c.mode = config::DaemonMode::kReplay;
  c.replay.speed = 2.0;
  c.lidar.pcap = (dir / "rec" / "lidar.pcap").string();
  c.nav.source = config::NavSource::kCapture;
  c.nav.capture = (dir / "rec" / "nav.gpchc").string();
  Pipeline p(c);
  p.start();
  auto published = [&] { return value(p.counters(), Ctr::kFramesPublished); };
  const auto until = std::chrono::steady_clock::now() + 60s;
  while (published() < 5 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(1ms);
  std::uint64_t allocations = 0, from = 0, to = 0;
  {
    test::AllocationScope scope;
    from = published();
    while (published() < 15 && !p.finished() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(1ms);
    }
    to = published();
    allocations = scope.count();
  }
  p.request_stop();
  p.join();
  std::printf("[ alloc ] %llu allocations while frames %llu..%llu were published\n",
              static_cast<unsigned long long>(allocations), static_cast<unsigned long long>(from),
              static_cast<unsigned long long>(to));
  EXPECT_GE(to, from + 9);
  EXPECT_EQ(allocations, 0U);
}

TEST(DaemonPipeline, StopIsPromptEvenWhilePacing) {
  test::TempDir dir("pipeline_stop");
  test::RecordingSpec spec;
  spec.frames = 5;
  (void)test::write_recording(dir / "rec", spec);
  config::DaemonConfig c = base_config(dir / "rec", shm_name("stop"), bench::free_udp_port());
  c.mode = config::DaemonMode::kReplay;
  c.replay.speed = 0.05;  // a packet every few ms, nav samples a second apart
  c.lidar.pcap = (dir / "rec" / "lidar.pcap").string();
  c.nav.source = config::NavSource::kCapture;
  c.nav.capture = (dir / "rec" / "nav.gpchc").string();
  Pipeline p(c);
  p.start();
  std::this_thread::sleep_for(400ms);
  const std::int64_t t0 = mono_ns();
  p.request_stop();
  p.join();
  const double ms = static_cast<double>(mono_ns() - t0) * 1e-6;
  std::printf("[ stop ] all four threads joined %.1f ms after the stop request\n", ms);
  EXPECT_LT(ms, 2000.0);  // sanity bound; the target is 200 ms (see the e2e SIGTERM test)
}

}  // namespace
}  // namespace pitseg::daemon
