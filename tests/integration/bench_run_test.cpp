// pitseg bench end to end on loopback: a short recording played to a spawned pitsegd (bench
// mode, MSOP/DIFOP over UDP, nav into a pty) with three faults; the report's counts add up.
// No timing assertions beyond generous bounds.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "bench/bench.hpp"
#include "support/daemon_recording.hpp"
#include "support/temp_dir.hpp"

namespace pitseg::bench {
namespace {

namespace fs = std::filesystem;

TEST(BenchRun, SpawnedDaemonWithFaultsAccountsForEveryFrame) {
  test::TempDir dir("bench_run");
  test::RecordingSpec spec;
  spec.frames = 40;
  spec.nav_lead_s = 0.3;
  spec.nav_tail_s = 0.3;
  (void)test::write_recording(dir / "rec", spec);
  BenchOptions o;
  o.recording = dir / "rec";
  o.daemon = PITSEG_DAEMON_PATH;
  o.out = dir / "out";
  o.progress = false;
  o.settle_s = 1.0;
  o.faults = {parse_fault("loss:at=0.5,for=0.8,p=20,burst=5"), parse_fault("consumer-stop:at=1.6,for=0.5"),
              parse_fault("nav-dropout:at=2.5,for=0.8")};
  const BenchReport r = run_bench(o);
  print_report(stdout, r);

  EXPECT_TRUE(r.alive);
  EXPECT_EQ(r.exit_text, "exit 0");  // SIGTERM: a clean stop
  EXPECT_EQ(r.feed.frames, 40U);
  EXPECT_EQ(r.feed.loops, 1U);
  ASSERT_TRUE(r.have_status);
  const pitseg_status& s = r.final_status;
  EXPECT_TRUE(r.accounted);
  EXPECT_EQ(s.frames_received, s.frames_published + s.frames_skipped + s.frames_dropped);
  EXPECT_EQ(static_cast<std::int64_t>(r.feed.frames), static_cast<std::int64_t>(s.frames_received) + r.frames_not_received);
  EXPECT_LE(s.frames_received, 41U);  // a lost first packet may at most split one frame
  EXPECT_GT(s.frames_published, 0U);  // under ThreadSanitizer the core skips many (accounted for above)
  EXPECT_GT(s.packets_missing, 0U);           // the loss was seen by the daemon
  EXPECT_GT(r.feed.lidar_faults.dropped, 0U);
  EXPECT_GT(r.feed.nav_dropped, 0U);
  EXPECT_LE(r.frames_seen, s.frames_published);
  EXPECT_LE(r.frames_matched, r.frames_seen);
  EXPECT_EQ(r.e2e.n, r.frames_matched);
  EXPECT_GT(r.e2e.n, 0U);
  EXPECT_GT(r.e2e.p50, 0.0);
  EXPECT_LT(r.e2e.p50, 2000.0);  // sanity only
  EXPECT_LE(r.e2e.p50, r.e2e.p99);
  EXPECT_GE(r.cpu_percent, 0.0);
  EXPECT_GT(r.proc_end.rss_kb, 0U);
  ASSERT_EQ(r.faults.size(), 3U);
  for (const FaultResult& f : r.faults) {
    std::printf("[ fault ] %s: %s -> %s%s\n", describe(f.spec).c_str(), f.measured.c_str(), f.pass ? "pass" : "fail: ",
                f.why.c_str());
    EXPECT_LE(f.published, f.received + 1);
  }
  EXPECT_NE(r.faults[0].frame_flags & PITSEG_FLAG_FRAME_INCOMPLETE, 0U);
  EXPECT_TRUE(fs::exists(o.out / "latency.png"));
  EXPECT_TRUE(fs::exists(o.out / "report.json"));
  EXPECT_GT(fs::file_size(o.out / "pitsegd.log"), 0U);
  // Where the latency went: the frames at or below the median and the slowest 1 %, their parts
  // from the daemon's slot metadata. (No part is bounded by the e2e figure here: with packets
  // lost, a frame's last packet sent is not the one that completed it.)
  EXPECT_GE(r.typical.n, r.e2e.n / 2);
  EXPECT_GE(r.slowest.n, 1U);
  EXPECT_LE(r.typical.e2e, r.slowest.e2e);
  EXPECT_GT(r.typical.segment, 0.0);
  EXPECT_NEAR(r.slowest.queue + r.slowest.nav_wait + r.slowest.segment + r.slowest.handoff + r.slowest.other,
              r.slowest.e2e, 1e-9);
  // ... and one row per frame seen.
  std::ifstream csv(o.out / "frames.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("pass,frame,e2e_ms,in_daemon_ms,queue_ms,nav_wait_ms,segment_ms,", 0), 0U) << line;
  std::size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, r.frames_seen);
}

// A daemon that cannot start is a clear error, not a hang.
TEST(BenchRun, DaemonThatExitsAtOnceIsReported) {
  test::TempDir dir("bench_bad_daemon");
  test::RecordingSpec spec;
  spec.frames = 3;
  (void)test::write_recording(dir / "rec", spec);
  BenchOptions o;
  o.recording = dir / "rec";
  o.daemon = PITSEG_DAEMON_PATH;
  o.sets = {"core.period_ms=nonsense"};
  o.progress = false;
  o.startup_timeout_s = 20.0;
  EXPECT_THROW((void)run_bench(o), std::runtime_error);
}

}  // namespace
}  // namespace pitseg::bench
