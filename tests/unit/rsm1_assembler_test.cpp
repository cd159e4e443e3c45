// Frame assembly by sequence number: the spec's T5 cases and the faults a real network makes.
#include <gtest/gtest.h>

#include "pitseg/drivers/rsm1/frame_assembler.hpp"
#include "support/frame_sink.hpp"

namespace pitseg::drivers::rsm1 {
namespace {

using test::CollectingSink;
using test::dual_packet_time_us;
using test::feed;
using test::feed_at;
using test::packet_time_us;

class Assembler : public ::testing::Test {
 protected:
  CollectingSink sink{3};
  FrameAssembler a{AssemblerConfig{}, sink};
  void frame(int k, int first = 1, int last = 630) {
    for (int p = first; p <= last; ++p) feed(a, k, p);
  }
};

TEST_F(Assembler, TwoFullFramesCloseAtTheLastPacket) {
  frame(0);
  ASSERT_EQ(sink.delivered.size(), 1U);  // closed at psn 630, no wait for the next frame
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& m = sink.delivered[i].meta;
    EXPECT_EQ(m.sequence, i);
    EXPECT_TRUE(m.complete);
    EXPECT_FALSE(m.partial_start);
    EXPECT_EQ(m.packets_received, 630U);
    EXPECT_EQ(m.packets_missing, 0U);
    EXPECT_EQ(m.valid_points, 630U);
    EXPECT_EQ(sink.delivered[i].x.size(), core::kPointsPerFrameSingle);
    EXPECT_EQ(m.temperature_c, 40);
    EXPECT_EQ(m.return_mode, core::ReturnMode::kStrongest);
    EXPECT_EQ(m.sync_mode, core::TimeSyncMode::kPtp);
  }
  // Point index = (psn - 1) * 125 + block * 5 + channel.
  const auto& f = sink.delivered[1];
  EXPECT_EQ(f.valid[(300 - 1) * 125], 1);
  EXPECT_NEAR(f.x[(300 - 1) * 125], (200 + 300) * 0.005, 1e-5);
  EXPECT_EQ(f.valid[(300 - 1) * 125 + 1], 0);
  // Per-point time: packet time + block offset (block 3 -> 18 µs), relative to the frame stamp.
  EXPECT_EQ(f.meta.stamp_utc_us + f.time_us[(10 - 1) * 125 + 3 * 5],
            test::packet_time_us(1, 10) + 18);
  EXPECT_EQ(a.stats().frames, 2U);
  EXPECT_EQ(a.stats().rewinds, 0U);
}

TEST_F(Assembler, FirstPartialFrameIsFlagged) {
  frame(0, 300, 630);
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 2U);
  const auto& m = sink.delivered[0].meta;
  EXPECT_TRUE(m.partial_start);
  EXPECT_FALSE(m.complete);
  EXPECT_EQ(m.packets_received, 331U);
  EXPECT_EQ(m.packets_missing, 299U);
  EXPECT_EQ(sink.delivered[0].valid[0], 0);  // lost packets keep their slots, invalid
  EXPECT_FALSE(sink.delivered[1].meta.partial_start);
  EXPECT_TRUE(sink.delivered[1].meta.complete);
}

TEST_F(Assembler, LostLastPacketSplitsAtRewind) {
  frame(0, 1, 629);
  EXPECT_TRUE(sink.delivered.empty());
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_missing, 1U);
  EXPECT_EQ(sink.delivered[0].valid[629 * 125], 0);
  EXPECT_EQ(a.stats().rewinds, 1U);
  EXPECT_EQ(a.stats().frames_incomplete, 1U);
}

TEST_F(Assembler, LatePacketWithinWindowStaysInFrame) {
  frame(0, 1, 100);
  feed(a, 0, 102);
  feed(a, 0, 101);
  frame(0, 103, 630);
  ASSERT_EQ(sink.delivered.size(), 1U);
  EXPECT_TRUE(sink.delivered[0].meta.complete);
  EXPECT_EQ(sink.delivered[0].meta.packets_late, 1U);
  EXPECT_EQ(a.stats().late, 1U);
}

TEST_F(Assembler, LostFirstPacketOfNextFrame) {
  frame(0);
  frame(1, 2, 630);
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[1].meta.packets_missing, 1U);
  EXPECT_FALSE(sink.delivered[1].meta.partial_start);  // only the first frame after start
}

TEST_F(Assembler, DuplicatesAreDroppedAndCounted) {
  frame(0, 1, 50);
  feed(a, 0, 50);
  feed(a, 0, 20);
  frame(0, 51, 630);
  ASSERT_EQ(sink.delivered.size(), 1U);
  EXPECT_EQ(sink.delivered[0].meta.packets_duplicate, 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_received, 630U);
  EXPECT_EQ(a.stats().duplicates, 2U);
}

// Found by `pitseg bench --fault duplicate`: a duplicate of a packet from the last quarter of the
// frame used to close the frame (a "rewind") and open a bogus one-packet frame.
TEST_F(Assembler, DuplicatesLateInTheFrameDoNotSplitIt) {
  frame(0, 1, 600);
  feed(a, 0, 600);
  feed(a, 0, 550);
  frame(0, 601, 630);
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_duplicate, 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_missing, 0U);
  EXPECT_TRUE(sink.delivered[1].meta.complete);
  EXPECT_EQ(a.stats().rewinds, 0U);
  EXPECT_EQ(a.stats().duplicates, 2U);
}

TEST_F(Assembler, StragglerAcrossTheBoundaryIsDroppedNotAFrame) {
  frame(0, 1, 627);
  feed(a, 0, 629);
  feed(a, 0, 630);  // closes frame 0 without 628
  feed(a, 0, 628);  // arrives after the close
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_missing, 1U);
  EXPECT_TRUE(sink.delivered[1].meta.complete);
  EXPECT_EQ(a.stats().late_dropped, 1U);
}

TEST_F(Assembler, BadSequenceNumbersAreDropped) {
  feed(a, 0, 0);
  feed(a, 0, 631);
  EXPECT_EQ(a.stats().bad_psn, 2U);
  frame(0);
  ASSERT_EQ(sink.delivered.size(), 1U);
  EXPECT_TRUE(sink.delivered[0].meta.complete);
}

TEST_F(Assembler, SensorSilenceClosesTheFrame) {
  frame(0, 1, 200);
  frame(5, 201, 630);  // half a second later
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_received, 200U);
  EXPECT_EQ(a.stats().time_gaps, 1U);
}

TEST_F(Assembler, NoFreeBufferDropsTheFrameAndCountsIt) {
  sink.starve(true);
  frame(0);
  sink.starve(false);
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 1U);
  EXPECT_EQ(sink.delivered[0].meta.sequence, 1U);  // the gap in sequence shows the drop
  EXPECT_EQ(a.stats().frames_no_buffer, 1U);
  EXPECT_EQ(a.stats().packets_no_buffer, 630U);
}

TEST_F(Assembler, DualReturnKeepsBothPacketsAndReturnNumbers) {
  for (int p = 1; p <= 1260; ++p) {
    feed_at(a, p, dual_packet_time_us(0, p), 0x00, static_cast<std::uint8_t>(p % 2 == 1 ? 1 : 2));
  }
  ASSERT_EQ(sink.delivered.size(), 1U);
  const auto& f = sink.delivered[0];
  EXPECT_EQ(f.x.size(), 2 * core::kPointsPerFrameSingle);
  EXPECT_EQ(f.meta.return_mode, core::ReturnMode::kDual);
  EXPECT_EQ(f.meta.packets_expected, 1260U);
  EXPECT_TRUE(f.meta.complete);
  EXPECT_EQ(f.return_num[0], 1);
  EXPECT_EQ(f.return_num[125], 2);
}

TEST_F(Assembler, ModeChangeClosesTheFrame) {
  frame(0, 1, 100);
  for (int p = 101; p <= 1260; ++p) feed_at(a, p, dual_packet_time_us(0, p), 0x00, 1);
  ASSERT_GE(sink.delivered.size(), 1U);
  EXPECT_EQ(sink.delivered[0].meta.packets_received, 100U);
  EXPECT_EQ(a.stats().mode_changes, 1U);
}

// Found by `pitseg bench --fault corrupt` (random bytes in 2 % of the datagrams): one packet
// whose psn, time or mode byte was hit closed the frame, and the packets after it opened another
// (148 frames for 90 sent). An off-timeline packet now costs itself only.
TEST_F(Assembler, ACorruptSequenceNumberCostsOnePacketNotTheFrame) {
  frame(0, 1, 199);
  feed_at(a, 3, packet_time_us(0, 200));    // low byte hit: far back (was a rewind)
  frame(0, 201, 299);
  feed_at(a, 630, packet_time_us(0, 300));  // looks like the last packet (closed the frame)
  frame(0, 301, 399);
  feed_at(a, 470, packet_time_us(0, 400));  // a jump forward (later packets looked far back)
  frame(0, 401, 630);
  frame(1);
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_missing, 3U);
  EXPECT_TRUE(sink.delivered[1].meta.complete);
  EXPECT_EQ(a.stats().inconsistent, 3U);
  EXPECT_EQ(a.stats().rewinds, 0U);
}

TEST_F(Assembler, ACorruptTimeOrModeByteCostsOnePacketNotTheFrame) {
  frame(0, 1, 99);
  feed_at(a, 100, packet_time_us(0, 100) + 65'536'000'000);  // a seconds byte: a "clock jump"
  frame(0, 101, 199);
  feed_at(a, 200, packet_time_us(0, 200) + 65'536);  // a microseconds byte: a "gap"
  frame(0, 201, 299);
  feed_at(a, 300, packet_time_us(0, 300), 0x00);  // wave mode byte: a "mode change"
  frame(0, 301, 630);
  ASSERT_EQ(sink.delivered.size(), 1U);
  EXPECT_EQ(sink.delivered[0].meta.packets_missing, 3U);
  EXPECT_EQ(a.stats().inconsistent, 3U);
  EXPECT_EQ(a.stats().clock_jumps + a.stats().time_gaps + a.stats().mode_changes, 0U);
}

TEST_F(Assembler, ARealClockJumpIsConfirmedByTheNextPacketAndLosesNothing) {
  frame(0, 1, 300);
  const std::int64_t jump = 10'000'000;
  for (int p = 301; p <= 630; ++p) feed_at(a, p, packet_time_us(0, p) + jump);
  for (int p = 1; p <= 630; ++p) feed_at(a, p, packet_time_us(1, p) + jump);
  ASSERT_EQ(sink.delivered.size(), 3U);
  EXPECT_EQ(sink.delivered[0].meta.packets_received, 300U);
  EXPECT_EQ(sink.delivered[1].meta.packets_received, 330U);  // the held packet opened it
  EXPECT_EQ(sink.delivered[1].meta.stamp_utc_us, packet_time_us(0, 301) + jump);
  EXPECT_TRUE(sink.delivered[2].meta.complete);
  EXPECT_EQ(a.stats().clock_jumps, 1U);
  EXPECT_EQ(a.stats().inconsistent, 0U);
}

TEST_F(Assembler, ASensorRestartMidFrameIsARewind) {
  frame(0, 1, 300);
  for (int p = 1; p <= 630; ++p) feed_at(a, p, packet_time_us(0, 301) + (p - 1) * 158);
  ASSERT_EQ(sink.delivered.size(), 2U);
  EXPECT_EQ(sink.delivered[0].meta.packets_received, 300U);
  EXPECT_TRUE(sink.delivered[1].meta.complete);
  EXPECT_EQ(a.stats().rewinds, 1U);
  EXPECT_EQ(a.stats().inconsistent, 0U);
}

TEST_F(Assembler, ACorruptFirstPacketDoesNotMakeAFrameOfItsOwn) {
  frame(0);
  feed_at(a, 1, packet_time_us(1, 1) + 3'000'000);  // the next frame's first packet, time hit
  frame(1, 2, 630);
  frame(2);
  ASSERT_EQ(sink.delivered.size(), 3U);
  EXPECT_EQ(sink.delivered[1].meta.packets_received, 629U);
  EXPECT_EQ(a.stats().inconsistent, 1U);
  EXPECT_EQ(a.stats().packets, a.stats().packets_kept + a.stats().inconsistent);
  // At start-up, with nothing to compare against, the odd first packet opens a frame; the
  // next two agree on the real timeline, and the lone packet is discarded, not delivered.
  CollectingSink sink2{3};
  FrameAssembler b{AssemblerConfig{}, sink2};
  feed_at(b, 1, packet_time_us(0, 1) + 3'000'000);
  for (int p = 2; p <= 630; ++p) feed(b, 0, p);
  ASSERT_EQ(sink2.delivered.size(), 1U);
  EXPECT_EQ(sink2.delivered[0].meta.sequence, 0U);
  EXPECT_EQ(sink2.delivered[0].meta.packets_received, 629U);
  EXPECT_EQ(b.stats().inconsistent, 1U);
  EXPECT_EQ(b.stats().packets, b.stats().packets_kept + b.stats().inconsistent);
}

TEST_F(Assembler, FlushDeliversTheOpenFrame) {
  frame(0, 1, 10);
  a.flush();
  ASSERT_EQ(sink.delivered.size(), 1U);
  EXPECT_EQ(sink.delivered[0].meta.packets_received, 10U);
  a.flush();  // nothing open: nothing more
  EXPECT_EQ(sink.delivered.size(), 1U);
}

}  // namespace
}  // namespace pitseg::drivers::rsm1
