// RS-M1 receiver: a stream of datagrams on the MSOP, DIFOP and other ports through
// decode_msop_header / decode_difop / MsopDecoder / FrameAssembler, with the counters and every
// delivered frame checked.
//
// Input: one config byte, then records of [control byte][u16 length][bytes]. Control bits 0-1:
// port (0, 3 MSOP; 1 DIFOP; 2 other), bits 2-5: receive-time step (x 100 µs), bit 6: the bytes
// overwrite a DIFOP template after its magic, bit 7: an MSOP template after its magic (so short
// records make well-formed packets); otherwise the bytes are the datagram as they are.

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/drivers/rsm1/difop.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"
#include "pitseg/drivers/rsm1/wire.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers;

class CheckingSink final : public rsm1::FrameSink {
 public:
  CheckingSink() {
    for (auto& f : pool_) f = std::make_unique<core::Frame>();
  }
  void reset(bool starve_every_other) {
    free_.clear();
    for (auto& f : pool_) free_.push_back(f.get());
    starve_ = starve_every_other;
    asks_ = 0;
    delivered = 0;
  }
  core::Frame* acquire_frame() noexcept override {
    ++asks_;
    if ((starve_ && asks_ % 2 == 0) || free_.empty()) return nullptr;
    core::Frame* f = free_.back();
    free_.pop_back();
    return f;
  }
  void frame_ready(core::Frame& f) noexcept override {
    const core::FrameMeta& m = f.meta;
    PITSEG_FUZZ_CHECK(m.packets_expected == 630 || m.packets_expected == 1260);
    PITSEG_FUZZ_CHECK(f.size() == std::size_t{m.packets_expected} * core::kPointsPerPacket);
    PITSEG_FUZZ_CHECK(m.packets_received + m.packets_missing == m.packets_expected);
    PITSEG_FUZZ_CHECK(m.complete == (m.packets_missing == 0));
    std::uint32_t valid = 0;
    const auto x = f.x(), y = f.y(), z = f.z();
    const auto v = f.valid();
    for (std::size_t i = 0; i < f.size(); ++i) {
      PITSEG_FUZZ_CHECK(v[i] <= 1);
      if (v[i] == 0) {
        PITSEG_FUZZ_CHECK(x[i] == 0.0F && y[i] == 0.0F && z[i] == 0.0F);
        continue;
      }
      ++valid;
      const float r = std::sqrt(x[i] * x[i] + y[i] * y[i] + z[i] * z[i]);
      PITSEG_FUZZ_CHECK(std::isfinite(r) && r > 0.19F && r < 200.01F);
      PITSEG_FUZZ_CHECK(x[i] > 0.0F);  // within ±70° azimuth, ±25° elevation: in front
    }
    PITSEG_FUZZ_CHECK(valid == m.valid_points);
    ++delivered;
    free_.push_back(&f);
  }
  std::uint64_t delivered = 0;

 private:
  std::array<std::unique_ptr<core::Frame>, 2> pool_;
  std::vector<core::Frame*> free_;
  bool starve_ = false;
  std::uint64_t asks_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static CheckingSink sink;
  fuzz::FuzzInput in(data, size);
  const std::uint8_t cfg = in.u8();
  rsm1::ReceiverConfig config;
  config.difop_layout = static_cast<rsm1::DifopLayout>(cfg & 0x03);
  config.assembler.reorder_window = static_cast<std::uint16_t>((cfg >> 2) & 0x0F);
  sink.reset((cfg & 0x40) != 0);
  rsm1::Receiver receiver(config, sink);

  std::array<std::uint8_t, rsm1::kMsopLen> msop{};
  std::array<std::uint8_t, rsm1::kDifopLen> difop{};
  std::int64_t host_ns = 1'700'000'000'000'000'000;
  std::uint64_t datagrams = 0;
  while (!in.empty()) {
    const std::uint8_t ctl = in.u8();
    const auto bytes = in.record();
    net::Datagram d;
    if ((ctl & 0x80) != 0) {
      msop.fill(0);
      std::copy(rsm1::kMsopMagic.begin(), rsm1::kMsopMagic.end(), msop.begin());
      std::copy_n(bytes.begin(), std::min(bytes.size(), msop.size() - 4), msop.begin() + 4);
      d.payload = msop;
    } else if ((ctl & 0x40) != 0) {
      difop.fill(0);
      std::copy(rsm1::kDifopMagic.begin(), rsm1::kDifopMagic.end(), difop.begin());
      std::copy_n(bytes.begin(), std::min(bytes.size(), difop.size() - 8), difop.begin() + 8);
      d.payload = difop;
    } else {
      d.payload = bytes;
    }
    switch (ctl & 0x03) {
      case 1: d.dst_port = config.difop_port; break;
      case 2: d.dst_port = 1234; break;
      default: d.dst_port = config.msop_port; break;
    }
    host_ns += std::int64_t{(ctl >> 2) & 0x0F} * 100'000;
    d.stamp_ns = host_ns;

    // The pure decoders on every datagram, whatever its port.
    rsm1::MsopHeader h;
    if (rsm1::decode_msop_header(d.payload, h) == rsm1::MsopStatus::kOk) {
      PITSEG_FUZZ_CHECK(h.time_us() >= 0);
    }
    for (int layout = 0; layout < 4; ++layout) {
      rsm1::DifopInfo info;
      (void)rsm1::decode_difop(d.payload, static_cast<rsm1::DifopLayout>(layout), info);
    }
    receiver.on_datagram(d);
    ++datagrams;
  }
  receiver.flush();

  const rsm1::ReceiverStats& r = receiver.stats();
  PITSEG_FUZZ_CHECK(r.datagrams == datagrams);
  PITSEG_FUZZ_CHECK(r.datagrams == r.msop + r.difop + r.other_port + r.msop_wrong_length +
                                       r.msop_wrong_magic + r.msop_is_difop + r.difop_wrong_length +
                                       r.difop_wrong_magic + r.difop_is_msop);
  const rsm1::AssemblerStats& a = receiver.assembler_stats();
  PITSEG_FUZZ_CHECK(a.packets == r.msop);
  PITSEG_FUZZ_CHECK(a.packets ==
                    a.packets_kept + a.bad_psn + a.duplicates + a.late_dropped + a.packets_no_buffer +
                        a.inconsistent);
  PITSEG_FUZZ_CHECK(a.frames == sink.delivered);
  PITSEG_FUZZ_CHECK(a.frames_incomplete <= a.frames);
  return 0;
}
