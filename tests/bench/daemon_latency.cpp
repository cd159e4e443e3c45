// pitseg_bench_daemon_latency: the daemon's latency budget, measured (DESIGN.md "Budgets":
// last packet of a frame received -> labels published, p99 <= 10 ms). Runs pitsegd's pipeline in
// bench mode and plays a recording to it over loopback as the HIL bench does (MSOP/DIFOP over UDP
// at the pcap's packet pace, $GPCHC into a pty), with a shared-memory consumer. Prints two
// histograms: inside the daemon (kernel receive stamp of the frame's last packet -> shm and UDP
// written) and as a consumer sees it (last packet sent -> frame copied out of shared memory).
// Not a test: budgets are reported, not asserted.
//   pitseg_bench_daemon_latency <recording> [--map DIR] [--speed S] [--rt]
#include <atomic>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "pitseg/daemon/clock.hpp"
#include "pitseg/daemon/latency_histogram.hpp"
#include "pitseg/daemon/pipeline.hpp"
#include "pitseg/drivers/publish/shm_reader.hpp"
#include "bench/feeder.hpp"

int main(int argc, char** argv) {
  using namespace pitseg;
  namespace fs = std::filesystem;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <recording> [--map DIR] [--speed S] [--rt]\n", argv[0]);
    return 2;
  }
  const fs::path rec = argv[1];
  config::DaemonConfig c;
  double speed = 1.0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--map" && i + 1 < argc) c.map = argv[++i];
    if (a == "--speed" && i + 1 < argc) speed = std::atof(argv[++i]);
    if (a == "--rt") {
      c.realtime.core.priority = 50;
      c.realtime.publish.priority = 49;
      c.realtime.lidar.priority = 48;
      c.realtime.nav.priority = 47;
    }
  }
  bench::Pty pty;
  c.mode = config::DaemonMode::kBench;
  c.rig = (rec / "rig.yaml").string();
  c.lidar.bind_address = "127.0.0.1";
  c.lidar.msop_port = bench::free_udp_port();
  c.lidar.difop_port = bench::free_udp_port();
  c.nav.source = config::NavSource::kSerial;
  c.nav.device = pty.slave_path();
  c.output.shm.name = "/pitseg_bench_" + std::to_string(getpid());
  c.output.udp.port = bench::free_udp_port();

  daemon::Pipeline p(c);
  std::printf("%s\n", p.describe().c_str());
  std::atomic<bool> stop{false};
  std::mutex m;
  std::map<std::int64_t, std::int64_t> received_ns;  // frame stamp -> CLOCK_REALTIME copied out
  std::thread consumer([&] {
    drivers::publish::ShmReader r(c.output.shm.name, std::chrono::seconds(2));
    drivers::publish::ShmFrameCopy f;
    while (!stop.load()) {
      if (r.read_latest(f) == drivers::publish::ShmReadStatus::kOk) {
        const std::int64_t now = daemon::real_ns();
        const std::lock_guard<std::mutex> lock(m);
        received_ns[f.meta.stamp_utc_us] = now;
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
  });
  p.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  bench::FeedConfig feed;
  feed.recording = rec;
  feed.msop_port = c.lidar.msop_port;
  feed.difop_port = c.lidar.difop_port;
  feed.pty = &pty;
  feed.speed = speed;
  const bench::FeedResult fed = bench::feed_recording(feed);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  p.request_stop();
  p.join();
  stop.store(true);
  consumer.join();

  const daemon::RunSummary& s = p.summary();
  const daemon::CounterValues k = p.counters();
  using daemon::Ctr;
  using daemon::value;
  daemon::LatencyHistogram consumer_side;
  for (const auto& [stamp, sent] : fed.last_sent_ns) {
    const auto it = received_ns.find(stamp);
    if (it != received_ns.end()) consumer_side.record(it->second - sent);
  }
  std::printf("frames sent %llu, received %llu, published %llu, skipped %llu, dropped %llu, packets missing %llu, "
              "deadline misses %llu\n",
              static_cast<unsigned long long>(fed.frames), static_cast<unsigned long long>(value(k, Ctr::kFramesReceived)),
              static_cast<unsigned long long>(value(k, Ctr::kFramesPublished)),
              static_cast<unsigned long long>(value(k, Ctr::kFramesSkipped)),
              static_cast<unsigned long long>(value(k, Ctr::kFramesDropped)),
              static_cast<unsigned long long>(value(k, Ctr::kPacketsMissing)),
              static_cast<unsigned long long>(value(k, Ctr::kDeadlineMisses)));
  auto line = [](const char* name, const daemon::LatencyHistogram& h) {
    std::printf("%-46s n %4llu  p50 %6.2f  p90 %6.2f  p99 %6.2f  max %6.2f ms\n", name,
                static_cast<unsigned long long>(h.count()), h.percentile_ms(0.5), h.percentile_ms(0.9),
                h.percentile_ms(0.99), h.max_ms());
  };
  line("daemon: last packet received -> published", s.latency);
  line("consumer: last packet sent -> copied from shm", consumer_side);
  line("core: segment()", s.core_time);
  line("core: waited for nav to cover the frame", s.nav_wait);
  std::printf("histogram, daemon (last packet received -> published):\n%s", s.latency.format_bins(20).c_str());
  std::printf("histogram, consumer (last packet sent -> copied from shm):\n%s", consumer_side.format_bins(20).c_str());
  return 0;
}
