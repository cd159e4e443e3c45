// cannelloni datagrams: decode_cannelloni (bounded output), the frame-by-frame walk the
// CannelloniReceiver does, re-encoding what was decoded, and the frames into the CGI-610 epoch
// assembler.
//
// Input: records of [u16 length][datagram]. The first record's first byte also picks the size of
// the output span (1..64 frames) so kOutputFull is reached.

#include <array>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/drivers/can/cannelloni.hpp"
#include "pitseg/drivers/cgi610/can_decoder.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  const std::size_t room = 1U + in.u8() % 64U;
  std::array<can::CanFrame, 64> frames;
  std::vector<std::uint8_t> encoded(can::kCannelloniMaxDatagram * 8);
  cgi610::CanEpochAssembler assembler;
  cgi610::NavSample sample;
  std::uint64_t offered = 0;
  while (!in.empty()) {
    const auto d = in.record();
    const can::CannelloniDecoded r =
        can::decode_cannelloni(d, std::span<can::CanFrame>(frames.data(), room));
    PITSEG_FUZZ_CHECK(r.frames <= room);
    PITSEG_FUZZ_CHECK(r.frames <= r.header.count);
    if (r.status == can::CannelloniStatus::kOk || r.status == can::CannelloniStatus::kCountMismatch) {
      PITSEG_FUZZ_CHECK(r.frames == r.header.count);
    }

    // The receiver's walk: frame by frame from the header, stopping at the first bad one.
    can::CannelloniHeader h;
    std::size_t walked = 0;
    if (can::parse_cannelloni_header(d, h) == can::CannelloniStatus::kOk) {
      std::size_t offset = can::kCannelloniHeaderLen;
      can::CanFrame f;
      for (std::size_t i = 0; i < h.count; ++i) {
        const std::size_t before = offset;
        if (can::decode_cannelloni_frame(d, offset, f) != can::CannelloniStatus::kOk) break;
        PITSEG_FUZZ_CHECK(offset > before && offset <= d.size());
        PITSEG_FUZZ_CHECK(f.len <= (f.fd ? can::kMaxFdLen : can::kMaxClassicLen));
        if (walked < r.frames) PITSEG_FUZZ_CHECK(can::same_frame(f, frames[walked]));
        ++walked;
        ++offered;
        if (assembler.add(f, sample)) (void)sample.usable();
      }
      PITSEG_FUZZ_CHECK(walked >= r.frames);
    }

    // What was decoded encodes to bytes that decode to the same frames.
    if (r.frames > 0) {
      std::size_t written = 0;
      const std::size_t n = can::encode_cannelloni(
          h.seq_no, std::span<const can::CanFrame>(frames.data(), r.frames), encoded, written);
      PITSEG_FUZZ_CHECK(written == r.frames);
      std::array<can::CanFrame, 64> again;
      const can::CannelloniDecoded r2 = can::decode_cannelloni(
          std::span<const std::uint8_t>(encoded.data(), n), again);
      PITSEG_FUZZ_CHECK(r2.status == can::CannelloniStatus::kOk && r2.frames == r.frames);
      for (std::size_t i = 0; i < r.frames; ++i) {
        PITSEG_FUZZ_CHECK(can::same_frame(frames[i], again[i]));
      }
    }
  }
  (void)assembler.flush(sample);
  PITSEG_FUZZ_CHECK(assembler.stats().frames == offered);
  return 0;
}
