// The daemon's building blocks: the SPSC ring across threads, the wake event's absolute
// deadlines, the latency histogram, the rate-limited fault log, journald priorities.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <atomic>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "pitseg/daemon/clock.hpp"
#include "pitseg/daemon/counters.hpp"
#include "pitseg/daemon/latency_histogram.hpp"
#include "pitseg/daemon/logging.hpp"
#include "pitseg/daemon/spsc_ring.hpp"
#include "pitseg/daemon/wake_event.hpp"

namespace pitseg::daemon {
namespace {

TEST(SpscRing, PassesEveryValueInOrderBetweenThreads) {
  SpscRing<std::uint32_t> ring(8);
  constexpr std::uint32_t kN = 200'000;
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < kN;) {
      if (ring.push(i)) ++i;
    }
  });
  std::uint32_t expect = 0, v = 0;
  bool ordered = true;
  while (expect < kN) {
    if (ring.pop(v)) {
      ordered = ordered && v == expect;
      ++expect;
    }
  }
  producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_TRUE(ring.empty());
}

TEST(SpscRing, FullRingRefusesInsteadOfBlocking) {
  SpscRing<int> ring(3);
  EXPECT_TRUE(ring.push(1));
  EXPECT_TRUE(ring.push(2));
  EXPECT_TRUE(ring.push(3));
  EXPECT_FALSE(ring.push(4));
  EXPECT_EQ(ring.available(), 3U);
}

TEST(WakeEvent, DeadlineSetAndCrossThreadWake) {
  WakeEvent e;
  const std::int64_t t0 = mono_ns();
  EXPECT_FALSE(e.wait_until(t0 + 30 * kNsPerMs));
  EXPECT_GE(mono_ns(), t0 + 30 * kNsPerMs);  // never before the absolute deadline
  EXPECT_FALSE(e.wait_until(t0 - kNsPerS));  // a deadline in the past returns at once
  e.set();
  EXPECT_TRUE(e.wait_until(mono_ns() + kNsPerS));  // already set: at once
  std::atomic<bool> woke{false};
  std::thread waiter([&] { woke = e.wait_until(mono_ns() + 5 * kNsPerS); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::int64_t t1 = mono_ns();
  e.set();
  waiter.join();
  EXPECT_TRUE(woke.load());
  EXPECT_LT(mono_ns() - t1, 2 * kNsPerS);  // sanity bound: woken, not timed out
}

TEST(LatencyHistogram, Percentiles) {
  LatencyHistogram h;
  EXPECT_EQ(h.percentile_ms(0.99), 0.0);
  for (int i = 1; i <= 100; ++i) h.record(std::int64_t{i} * kNsPerMs);  // 1..100 ms
  EXPECT_EQ(h.count(), 100U);
  EXPECT_NEAR(h.percentile_ms(0.5), 50.05, 0.06);
  EXPECT_NEAR(h.percentile_ms(0.99), 99.05, 0.06);
  EXPECT_DOUBLE_EQ(h.max_ms(), 100.0);
  EXPECT_NEAR(h.mean_ms(), 50.5, 1e-9);
  h.record(500 * kNsPerMs);  // beyond the buckets: overflow reports the maximum
  EXPECT_DOUBLE_EQ(h.percentile_ms(1.0), 500.0);
  LatencyHistogram g;
  g.merge(h);
  EXPECT_EQ(g.count(), 101U);
  EXPECT_NE(g.format_bins(5).find("  >=  5 ms"), std::string::npos);
}

TEST(FaultLog, FirstAtOnceThenAtMostOncePerInterval) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  auto logger = std::make_shared<spdlog::logger>("test", sink);
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  FaultLog log(10 * kNsPerS);
  Counters c;
  EXPECT_EQ(log.check(c.snapshot(), 1), 0);
  c.add(Ctr::kMsopWrongLength, 3);
  c.add(Ctr::kFramesReceived, 100);  // not a fault counter
  EXPECT_EQ(log.check(c.snapshot(), 2), 1);
  c.add(Ctr::kMsopWrongLength, 1000);  // a burst: counted, not logged per event
  EXPECT_EQ(log.check(c.snapshot(), 3), 0);
  EXPECT_EQ(log.check(c.snapshot(), 5 * kNsPerS), 0);
  EXPECT_EQ(log.check(c.snapshot(), 11 * kNsPerS), 1);
  EXPECT_EQ(log.check(c.snapshot(), 30 * kNsPerS), 0);  // nothing new
  spdlog::set_default_logger(previous);
  const std::string text = out.str();
  EXPECT_NE(text.find("3 MSOP datagrams with a wrong length (first seen"), std::string::npos) << text;
  EXPECT_NE(text.find("1000 MSOP datagrams with a wrong length in the last 11 s (total 1003)"), std::string::npos) << text;
}

TEST(Logging, JournalPrioritiesAndDetection) {
  EXPECT_EQ(journal_priority(spdlog::level::debug), 7);
  EXPECT_EQ(journal_priority(spdlog::level::info), 6);
  EXPECT_EQ(journal_priority(spdlog::level::warn), 4);
  EXPECT_EQ(journal_priority(spdlog::level::err), 3);
  EXPECT_EQ(journal_priority(spdlog::level::critical), 2);
  unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderr_is_journal());
  struct stat st {};
  ASSERT_EQ(fstat(2, &st), 0);
  const std::string js = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  setenv("JOURNAL_STREAM", js.c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  setenv("JOURNAL_STREAM", "1:2", 1);  // someone else's stream (inherited, stderr redirected)
  EXPECT_FALSE(stderr_is_journal());
  unsetenv("JOURNAL_STREAM");
}

}  // namespace
}  // namespace pitseg::daemon
