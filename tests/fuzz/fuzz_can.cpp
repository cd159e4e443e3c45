// CGI-610 CAN: candump log lines (parse_candump_line, and back through format_candump_line) and
// raw CAN frames into CanEpochAssembler under every protocol/byte-order setting. Every frame
// offered must land in exactly one counter; usable samples must hold plausible values.
//
// Input: one config byte, then records of [kind byte][u16 length][bytes]. Kind bit 0 clear: the
// bytes are one candump line. Set: a raw frame, id = 0x320 + (kind >> 4) (bit 1 set: the first
// four bytes are the whole canid_t instead), flags from bits 2-3, payload the remaining bytes.

#include <algorithm>
#include <cmath>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/cgi610/can_decoder.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers;

void check_sample(const cgi610::NavSample& s) {
  if (!s.usable()) return;
  PITSEG_FUZZ_CHECK(s.plausible);
  PITSEG_FUZZ_CHECK(std::isfinite(s.latitude_deg) && std::abs(s.latitude_deg) <= 90.0);
  PITSEG_FUZZ_CHECK(std::isfinite(s.longitude_deg) && std::abs(s.longitude_deg) <= 180.0);
  PITSEG_FUZZ_CHECK(std::isfinite(s.height_m) && std::isfinite(s.heading_deg));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  const std::uint8_t cfg = in.u8();
  cgi610::CanConfig config;
  config.protocol = (cfg & 1U) != 0 ? cgi610::CanProtocol::kV1 : cgi610::CanProtocol::kV2;
  config.order = (cfg & 2U) != 0 ? can::ByteOrder::kMotorola : can::ByteOrder::kIntel;
  config.extended_ids = (cfg & 4U) != 0;
  if ((cfg & 8U) != 0) config.ids.overrides[13] = 0x7FF;  // one message moved elsewhere
  config.leap_seconds = cfg >> 4;
  cgi610::CanEpochAssembler assembler(config);

  std::uint64_t offered = 0;
  std::uint64_t published = 0;
  cgi610::NavSample sample;
  std::int64_t stamp_ns = 1'716'022'857'000'000'000;
  while (!in.empty()) {
    const std::uint8_t kind = in.u8();
    auto bytes = in.record();
    can::CanFrame f;
    if ((kind & 1U) == 0) {
      if (can::parse_candump_line(fuzz::as_text(bytes), f) != can::CandumpLine::kFrame) continue;
      PITSEG_FUZZ_CHECK(f.stamp_ns >= 0);
      PITSEG_FUZZ_CHECK(f.len <= (f.fd ? can::kMaxFdLen : can::kMaxClassicLen));
      // The line written back reads back to the same frame.
      const std::string line = can::format_candump_line(f, {}, true);
      can::CanFrame g;
      PITSEG_FUZZ_CHECK(can::parse_candump_line(line, g) == can::CandumpLine::kFrame);
      PITSEG_FUZZ_CHECK(can::same_frame(f, g));
      PITSEG_FUZZ_CHECK(g.stamp_ns == f.stamp_ns);
      PITSEG_FUZZ_CHECK(g.interface_name() == f.interface_name());
    } else {
      if ((kind & 2U) != 0) {
        std::uint32_t id = 0;
        for (std::size_t k = 0; k < 4 && k < bytes.size(); ++k) id = (id << 8) | bytes[k];
        f.set_can_id(id);
        bytes = bytes.subspan(std::min<std::size_t>(4, bytes.size()));
      } else {
        f.id = 0x320U + (kind >> 4);
        f.extended = config.extended_ids;
      }
      f.fd = (kind & 4U) != 0;
      if ((kind & 8U) != 0) f.rtr = !f.fd;
      f.len = static_cast<std::uint8_t>(std::min(bytes.size(), f.fd ? can::kMaxFdLen : can::kMaxClassicLen));
      std::copy_n(bytes.begin(), f.len, f.data.begin());
      stamp_ns += 200'000;
      f.stamp_ns = stamp_ns;
    }
    ++offered;
    if (assembler.add(f, sample)) {
      ++published;
      check_sample(sample);
    }
  }
  if (assembler.flush(sample)) {
    ++published;
    check_sample(sample);
  }
  const cgi610::CanAssemblerStats& s = assembler.stats();
  PITSEG_FUZZ_CHECK(s.frames == offered);
  PITSEG_FUZZ_CHECK(s.frames == s.used + s.other_id + s.not_data + s.short_frame +
                                    s.not_in_protocol + s.no_epoch + s.duplicate + s.repeated_time);
  PITSEG_FUZZ_CHECK(s.after_publish <= s.used);
  PITSEG_FUZZ_CHECK(s.published == published);
  PITSEG_FUZZ_CHECK(s.published <= s.epochs);
  PITSEG_FUZZ_CHECK(s.published_incomplete <= s.published && s.implausible <= s.published);
  return 0;
}
