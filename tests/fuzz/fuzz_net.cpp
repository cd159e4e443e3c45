// Captured link-layer frames through parse_frame, Ipv4Reassembler and parse_udp: every span
// handed out must lie inside the bytes it came from.
//
// Input: one byte choosing the link type, then records of [time step byte][u16 length][frame].

#include <array>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/drivers/net/ipv4.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers;

constexpr std::array<int, 9> kLinks{1, 113, 276, 0, 108, 12, 101, 228, 147 /* unsupported */};

bool inside(std::span<const std::uint8_t> part, std::span<const std::uint8_t> whole) {
  return part.data() >= whole.data() && part.data() + part.size() <= whole.data() + whole.size();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  const int link = kLinks[in.u8() % kLinks.size()];
  net::Ipv4Reassembler reassembler(4, 1'000'000'000);
  std::int64_t stamp_ns = 0;
  std::uint64_t dropped = 0;
  while (!in.empty()) {
    stamp_ns += std::int64_t{in.u8()} * 10'000'000;
    const auto frame = in.record();
    net::Ipv4Packet ip;
    net::Datagram udp;
    switch (net::parse_frame(link, frame, ip, udp)) {
      case net::ParseStatus::kUdp:
        PITSEG_FUZZ_CHECK(inside(ip.payload, frame));
        PITSEG_FUZZ_CHECK(inside(udp.payload, ip.payload));
        break;
      case net::ParseStatus::kFragment: {
        PITSEG_FUZZ_CHECK(inside(ip.payload, frame));
        net::Ipv4Packet whole;
        const std::uint64_t before = dropped;
        if (reassembler.add(ip, stamp_ns, whole, dropped)) {
          PITSEG_FUZZ_CHECK(!whole.more_fragments && whole.fragment_offset == 0);
          PITSEG_FUZZ_CHECK(whole.payload.size() <= 65535);
          PITSEG_FUZZ_CHECK(whole.src == ip.src && whole.dst == ip.dst && whole.id == ip.id);
          if (net::parse_udp(whole, udp) == net::ParseStatus::kUdp) {
            PITSEG_FUZZ_CHECK(inside(udp.payload, whole.payload));
          }
        }
        PITSEG_FUZZ_CHECK(dropped >= before);
        break;
      }
      default: break;
    }
  }
  return 0;
}
