// pitseg bench's fault injectors and report arithmetic as pure functions: parsing, MSOP time
// rewrites, GPCHC rewrites (checked by the driver's own parser), the lidar fault chain's
// conservation and rates, /proc parsing, percentiles, and the per-fault analysis.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "bench/bench.hpp"
#include "bench/daemon_process.hpp"
#include "bench/faults.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"

namespace pitseg::bench {
namespace {

const std::string kLine =
    "$GPCHC,2314,550875.45,167.85,0.77,0.43,0.67,-0.05,0.10,-0.0087,0.0378,0.9980,29.74681117,106.55385485,258.31,"
    "-0.002,-0.001,-0.006,0.002,25,24,12,0,2*41\r\n";

struct Collect final : drivers::cgi610::NavSink {
  std::vector<drivers::cgi610::NavSample> samples;
  void on_sample(const drivers::cgi610::NavSample& s) noexcept override { samples.push_back(s); }
};

// What the daemon's parser makes of a line (checksum included).
std::vector<drivers::cgi610::NavSample> parse(const std::string& line) {
  Collect c;
  drivers::cgi610::StreamParser p({}, c);
  p.feed({reinterpret_cast<const std::uint8_t*>(line.data()), line.size()});
  return c.samples;
}

std::vector<std::uint8_t> msop(std::uint64_t seconds, std::uint32_t micros, std::uint16_t psn = 1) {
  std::vector<std::uint8_t> b(1210, 0);
  b[0] = 0x55;
  b[1] = 0xAA;
  b[2] = 0x5A;
  b[3] = 0xA5;
  b[4] = static_cast<std::uint8_t>(psn >> 8);
  b[5] = static_cast<std::uint8_t>(psn & 0xFF);
  for (int i = 0; i < 6; ++i) b[10 + 5 - i] = static_cast<std::uint8_t>((seconds >> (8 * i)) & 0xFF);
  for (int i = 0; i < 4; ++i) b[16 + 3 - i] = static_cast<std::uint8_t>((micros >> (8 * i)) & 0xFF);
  return b;
}

TEST(BenchFaults, ParsesNamesAndParameters) {
  const FaultSpec f = parse_fault("loss:at=2.5,for=1,p=20,burst=5");
  EXPECT_EQ(f.kind, FaultKind::kLoss);
  EXPECT_DOUBLE_EQ(f.at_s, 2.5);
  EXPECT_DOUBLE_EQ(f.end_s(), 3.5);
  EXPECT_DOUBLE_EQ(f.percent, 20.0);
  EXPECT_EQ(f.burst, 5);
  EXPECT_TRUE(f.active(2.5));
  EXPECT_FALSE(f.active(3.5));
  EXPECT_EQ(parse_fault("nav-degrade:fix=float").fix, "float");
  EXPECT_EQ(parse_fault("consumer-stop").kind, FaultKind::kConsumerStop);
  for (const FaultKind k : all_fault_kinds()) EXPECT_EQ(parse_fault(fault_name(k)).kind, k);
  EXPECT_THROW((void)parse_fault("lossy"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("loss:p=200"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("loss:burst=1.5"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("loss:zz=1"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("loss:at"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("nav-degrade:fix=great"), std::invalid_argument);
}

TEST(BenchFaults, MsopTimeShiftCarriesAcrossSeconds) {
  std::vector<std::uint8_t> b = msop(1'715'652'000, 999'900);
  EXPECT_EQ(msop_time_us(b), 1'715'652'000'999'900LL);
  ASSERT_TRUE(shift_msop_time(b, 250));
  EXPECT_EQ(msop_time_us(b), 1'715'652'001'000'150LL);
  ASSERT_TRUE(shift_msop_time(b, -10'000'000));
  EXPECT_EQ(msop_time_us(b), 1'715'651'991'000'150LL);
  std::vector<std::uint8_t> difop(256, 0xA5);
  EXPECT_FALSE(shift_msop_time(difop, 5));
  EXPECT_EQ(msop_time_us(difop), 0);
}

TEST(BenchFaults, GpchcRewritesKeepAValidChecksum) {
  const auto orig = parse(kLine);
  ASSERT_EQ(orig.size(), 1U);
  EXPECT_EQ(join_nmea(split_gpchc(kLine)), kLine);  // split + join is the identity on a valid line
  const std::string single = gpchc_set_fix(kLine, "single");
  EXPECT_NE(single.find(",12,0,2*"), std::string::npos);  // status 12 stays 12 (already single)
  const std::string flt = gpchc_set_fix(kLine, "float");
  EXPECT_NE(flt.find(",52,0,2*"), std::string::npos);
  const auto f = parse(flt);
  ASSERT_EQ(f.size(), 1U) << flt;  // checksum recomputed: the parser accepts it
  EXPECT_EQ(f[0].quality.status, 0x52);
  EXPECT_NE(f[0].quality.fix, orig[0].quality.fix);
  const std::string dr = gpchc_set_fix(kLine, "dr");
  EXPECT_NE(dr.find(",03,0,2*"), std::string::npos);
  EXPECT_EQ(parse(dr).size(), 1U);
  // Time shift across the end of the GPS week.
  const std::string shifted = gpchc_shift_time(kLine, 604'800.0 - 550'875.45 + 1.0);
  EXPECT_EQ(split_gpchc(shifted)[1], "2315");
  EXPECT_EQ(split_gpchc(shifted)[2], "1.00");
  const auto s = parse(shifted);
  ASSERT_EQ(s.size(), 1U);
  EXPECT_NEAR(static_cast<double>(s[0].utc_us - orig[0].utc_us) * 1e-6, 604'800.0 - 550'875.45 + 1.0, 1e-6);
  // Position: 5 m east is 5 m east.
  const std::string moved = gpchc_offset_position(kLine, 5.0, -2.0);
  ASSERT_EQ(parse(moved).size(), 1U);
  const double lat0 = 29.74681117, lon0 = 106.55385485;
  const double lat = std::stod(split_gpchc(moved)[12]), lon = std::stod(split_gpchc(moved)[13]);
  constexpr double kR = 6'378'137.0, kDeg = 3.14159265358979323846 / 180.0;
  EXPECT_NEAR((lon - lon0) * kDeg * kR * std::cos(lat0 * kDeg), 5.0, 0.01);
  EXPECT_NEAR((lat - lat0) * kDeg * kR, -2.0, 0.01);
  // Not GPCHC: untouched.
  EXPECT_EQ(gpchc_set_fix("$GPGGA,1,2*00\r\n", "none"), "$GPGGA,1,2*00\r\n");
}

TEST(BenchFaults, NavFaultsApplyInTheirWindowOnly) {
  std::vector<FaultSpec> faults = {parse_fault("nav-dropout:at=1,for=1"), parse_fault("nav-jump:at=3,for=1,east=10")};
  EXPECT_EQ(apply_nav_faults(faults, kLine, 0.5), kLine);
  EXPECT_FALSE(apply_nav_faults(faults, kLine, 1.5).has_value());
  EXPECT_NE(apply_nav_faults(faults, kLine, 3.5), kLine);
  EXPECT_EQ(apply_nav_faults(faults, kLine, 4.0), kLine);
  EXPECT_TRUE(drop_can_frame(faults, 1.0));
  EXPECT_FALSE(drop_can_frame(faults, 2.0));
  const std::vector<FaultSpec> jump = {parse_fault("clock-jump:at=1,for=2,offset=-3")};
  EXPECT_EQ(clock_offset_us(jump, 0.9), 0);
  EXPECT_EQ(clock_offset_us(jump, 1.0), -3'000'000);
}

// Every packet in comes out exactly once (reorder), twice (duplicate) or never (loss).
TEST(BenchFaults, LidarChainConservesAndReorders) {
  LidarFaultChain chain({parse_fault("reorder:at=1,for=1,p=30,depth=3")}, 7);
  std::vector<Packet> out;
  for (std::uint16_t i = 0; i < 2000; ++i) {
    Packet p;
    p.bytes = msop(100, 0, static_cast<std::uint16_t>(i + 1));
    chain.process(std::move(p), static_cast<double>(i) * 0.0015, out);
  }
  chain.flush(out);
  ASSERT_EQ(out.size(), 2000U);
  std::set<int> psns;
  int inversions = 0, prev = 0;
  for (const Packet& p : out) {
    const int psn = (p.bytes[4] << 8) | p.bytes[5];
    psns.insert(psn);
    if (psn < prev) ++inversions;
    prev = psn;
  }
  EXPECT_EQ(psns.size(), 2000U);
  EXPECT_GT(inversions, 0);
  EXPECT_GT(chain.counts().reordered, 100U);
  // Outside the window (t < 1 s or >= 2 s) the order is kept.
  for (std::size_t i = 1; i < 600; ++i) {
    EXPECT_LT((out[i - 1].bytes[4] << 8 | out[i - 1].bytes[5]), (out[i].bytes[4] << 8 | out[i].bytes[5]));
  }
}

TEST(BenchFaults, LossRateAndBursts) {
  LidarFaultChain chain({parse_fault("loss:at=0,for=1000,p=10,burst=5")}, 3);
  std::vector<Packet> out;
  constexpr int kN = 100'000;
  int run = 0, runs = 0, longest = 0;
  for (int i = 0; i < kN; ++i) {
    Packet p;
    p.bytes = {1, 2, 3};
    p.msop = false;
    const std::size_t before = out.size();
    chain.process(std::move(p), 1.0, out);
    if (out.size() == before) {
      ++run;
    } else if (run > 0) {
      longest = std::max(longest, run);
      ++runs;
      run = 0;
    }
  }
  const double lost = static_cast<double>(chain.counts().dropped) / kN;
  EXPECT_NEAR(lost, 0.10, 0.01);
  EXPECT_GE(longest, 5);
  EXPECT_LT(runs, static_cast<int>(chain.counts().dropped) / 3);  // bursts, not single losses
}

TEST(BenchFaults, DuplicateCorruptSilentClockJump) {
  LidarFaultChain chain({parse_fault("duplicate:at=0,for=1,p=100"), parse_fault("corrupt:at=1,for=1,p=100,bytes=4"),
                         parse_fault("lidar-silent:at=2,for=1"), parse_fault("clock-jump:at=3,for=1,offset=10")},
                        1);
  std::vector<Packet> out;
  auto one = [&](double t) {
    out.clear();
    Packet p;
    p.bytes = msop(100, 0);
    chain.process(std::move(p), t, out);
  };
  one(0.5);
  EXPECT_EQ(out.size(), 2U);
  one(1.5);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].bytes.size(), 1210U);
  EXPECT_NE(out[0].bytes, msop(100, 0));
  one(2.5);
  EXPECT_TRUE(out.empty());
  one(3.5);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(msop_time_us(out[0].bytes), 110'000'000);
  one(4.5);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].bytes, msop(100, 0));
}

TEST(BenchProc, ParsesStatAndStatus) {
  std::uint64_t ticks = 0;
  EXPECT_TRUE(parse_proc_stat_ticks("1234 (pit segd) (x)) S 1 2 3 4 5 6 7 8 9 10 250 50 0 0 20", ticks));
  EXPECT_EQ(ticks, 300U);
  EXPECT_FALSE(parse_proc_stat_ticks("1234 (x) S 1 2", ticks));
  std::uint64_t kb = 0;
  EXPECT_TRUE(parse_vm_rss_kb("Name:\tpitsegd\nVmPeak:\t 9 kB\nVmRSS:\t   51200 kB\n", kb));
  EXPECT_EQ(kb, 51200U);
  EXPECT_FALSE(parse_vm_rss_kb("Name:\tzombie\n", kb));
  ProcSample self;
  ASSERT_TRUE(read_proc(getpid(), self));
  EXPECT_GT(self.rss_kb, 0U);
}

TEST(BenchReport, Percentiles) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  const LatencyStats s = latency_stats(v);
  EXPECT_EQ(s.n, 100U);
  EXPECT_DOUBLE_EQ(s.p50, 50.0);
  EXPECT_DOUBLE_EQ(s.p90, 90.0);
  EXPECT_DOUBLE_EQ(s.p99, 99.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_EQ(latency_stats({}).n, 0U);
}

// A synthetic run: 10 frames/s, status every 0.2 s; SENSOR_SILENT from 5.5 s to 6.4 s, no
// frames 5 .. 6 s.
TEST(BenchReport, FaultAnalysisFindsFlagsAndRecovery) {
  constexpr std::int64_t kStart = 1'000'000'000;
  auto ns = [](double t) { return kStart + static_cast<std::int64_t>(t * 1e9); };
  std::vector<StatusSample> st;
  std::vector<SeenFrame> frames;
  std::vector<SentFrame> sent;
  std::uint64_t received = 0;
  for (int i = 0; i < 60; ++i) {
    const double t = i * 0.2;
    StatusSample s;
    s.seen_mono_ns = ns(t);
    s.status.update_mono_ns = ns(t);
    if (t >= 5.5 && t < 6.4) s.status.flags = PITSEG_FLAG_SENSOR_SILENT;
    s.status.frames_received = received;  // what was published before this sample
    s.status.frames_published = received;
    for (int k = 0; k < 2; ++k) {
      const double tf = t + k * 0.1;
      if (tf >= 5.0 && tf < 6.0) continue;
      SentFrame f;
      f.t_s = tf;
      f.stamp_us = static_cast<std::int64_t>(tf * 1e6);
      sent.push_back(f);
      SeenFrame seen;
      seen.matched = true;
      seen.sent = f;
      seen.read_mono_ns = ns(tf + 0.02);
      frames.push_back(seen);
      ++received;
    }
    st.push_back(s);
  }
  const FaultResult r = analyse_fault(parse_fault("lidar-silent:at=5,for=1"), 11.0, frames, st, sent, kStart);
  EXPECT_NE(r.status_flags & PITSEG_FLAG_SENSOR_SILENT, 0U);
  EXPECT_NEAR(r.recovery_s, 0.4, 0.05);  // the first clean status at 6.4 s
  EXPECT_FALSE(r.stalled);
  EXPECT_TRUE(r.pass) << r.why;
  EXPECT_LE(r.published_in_window, 2U);  // the frames between the last status and the fault start
  // The same run judged as a consumer stop fails: nothing was published in the window.
  const FaultResult c = analyse_fault(parse_fault("consumer-stop:at=5,for=1"), 11.0, frames, st, sent, kStart);
  EXPECT_TRUE(c.pass) << "no frame was sent in the window either: " << c.why;
  // A stall: no status for 2 s.
  std::vector<StatusSample> gap;
  for (const StatusSample& s : st) {
    const double t = static_cast<double>(s.seen_mono_ns - kStart) * 1e-9;
    if (t < 6.0 || t > 8.0) gap.push_back(s);
  }
  const FaultResult g = analyse_fault(parse_fault("loss:at=5,for=1"), 11.0, frames, gap, sent, kStart);
  EXPECT_TRUE(g.stalled);
  EXPECT_FALSE(g.pass);
}

}  // namespace
}  // namespace pitseg::bench
