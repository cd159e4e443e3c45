#pragma once
// Test helpers: a frame sink that keeps copies of delivered frames, and an MSOP stream maker.

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "pitseg/core/frame.hpp"
#include "pitseg/drivers/rsm1/encoder.hpp"
#include "pitseg/drivers/rsm1/frame_assembler.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"

namespace pitseg::test {

/// What a test wants to know about a delivered frame.
struct FrameCopy {
  core::FrameMeta meta;
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> valid, intensity, return_num;
  std::vector<std::int32_t> time_us;
};

/// Pool of `capacity` frames; copies each delivered frame and recycles it.
class CollectingSink : public drivers::rsm1::FrameSink {
 public:
  explicit CollectingSink(std::size_t pool = 2) {
    for (std::size_t i = 0; i < pool; ++i) {
      frames_.push_back(std::make_unique<core::Frame>());
      free_.push_back(frames_.back().get());
    }
  }
  core::Frame* acquire_frame() noexcept override {
    if (free_.empty() || starve_) return nullptr;
    core::Frame* f = free_.back();
    free_.pop_back();
    return f;
  }
  void frame_ready(core::Frame& f) noexcept override {
    FrameCopy c;
    c.meta = f.meta;
    c.x.assign(f.x().begin(), f.x().end());
    c.y.assign(f.y().begin(), f.y().end());
    c.z.assign(f.z().begin(), f.z().end());
    c.valid.assign(f.valid().begin(), f.valid().end());
    c.intensity.assign(f.intensity().begin(), f.intensity().end());
    c.return_num.assign(f.return_num().begin(), f.return_num().end());
    c.time_us.assign(f.time_us().begin(), f.time_us().end());
    delivered.push_back(std::move(c));
    free_.push_back(&f);
  }
  void starve(bool on) { starve_ = on; }

  std::vector<FrameCopy> delivered;

 private:
  std::vector<std::unique_ptr<core::Frame>> frames_;
  std::vector<core::Frame*> free_;
  bool starve_ = false;
};

/// A synthetic MSOP packet: point (b, c) of packet psn has range 1 m + psn mm, straight ahead,
/// except every point of block 0 channel 0 which is valid; the others "no return".
inline std::array<std::uint8_t, drivers::rsm1::kMsopLen> make_packet(
    std::uint16_t psn, std::int64_t time_us, std::uint8_t wave_mode = 0x04,
    std::uint8_t return_seq = 0) {
  drivers::rsm1::MsopBuilder b;
  b.set_header(psn, wave_mode, 0x02, time_us, 40);
  for (std::size_t blk = 0; blk < drivers::rsm1::kBlocksPerPacket; ++blk) {
    b.set_block(blk, static_cast<std::uint8_t>(blk * 6), return_seq);
    for (std::size_t ch = 0; ch < drivers::rsm1::kChannelsPerBlock; ++ch) {
      b.set_channel_raw(blk, ch, 0, 32768, 32768, 0);
    }
  }
  b.set_channel_raw(0, 0, static_cast<std::uint16_t>(200 + psn), 32768, 32768, 9);
  return b.bytes();
}

/// Time of packet psn of frame k in a regular 10 Hz stream (µs).
inline std::int64_t packet_time_us(int frame, int psn, std::int64_t t0 = 1'700'000'000'000'000) {
  return t0 + frame * 100'000 + static_cast<std::int64_t>((psn - 1) * 158.7);
}

/// Feeds one packet with the given sensor time into an assembler.
inline drivers::rsm1::AddResult feed_at(drivers::rsm1::FrameAssembler& a, int psn,
                                        std::int64_t time_us, std::uint8_t wave_mode = 0x04,
                                        std::uint8_t return_seq = 0) {
  const auto bytes = make_packet(static_cast<std::uint16_t>(psn), time_us, wave_mode, return_seq);
  drivers::rsm1::MsopHeader h;
  (void)drivers::rsm1::decode_msop_header(bytes, h);
  return a.add(bytes, h, time_us * 1000);
}

/// Feeds packets (frame, psn) into an assembler.
inline drivers::rsm1::AddResult feed(drivers::rsm1::FrameAssembler& a, int frame, int psn,
                                     std::uint8_t wave_mode = 0x04, std::uint8_t return_seq = 0) {
  return feed_at(a, psn, packet_time_us(frame, psn), wave_mode, return_seq);
}

/// Time of packet psn of dual-return frame k: 1260 packets over the same 100 ms.
inline std::int64_t dual_packet_time_us(int frame, int psn,
                                        std::int64_t t0 = 1'700'000'000'000'000) {
  return t0 + frame * 100'000 + static_cast<std::int64_t>((psn - 1) * (100'000.0 / 1260));
}

}  // namespace pitseg::test
