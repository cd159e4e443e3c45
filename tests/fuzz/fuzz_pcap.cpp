// A whole capture file through PcapSource (libpcap's file reader, then link/IPv4/UDP parsing and
// fragment reassembly), and what it hands out through the RS-M1 receiver. Every frame read must
// land in one counter.
//
// Input: the bytes of a pcap or pcapng file. The MSOP/DIFOP port filter (BPF) is on when the last
// byte is odd (a pcap record's last byte is payload, so this costs the format nothing).

#include <sys/mman.h>
#include <unistd.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers;

class DropSink final : public rsm1::FrameSink {
 public:
  DropSink() : frame_(std::make_unique<core::Frame>()) {}
  core::Frame* acquire_frame() noexcept override { return frame_.get(); }
  void frame_ready(core::Frame& f) noexcept override {
    PITSEG_FUZZ_CHECK(f.meta.packets_received + f.meta.packets_missing == f.meta.packets_expected);
  }

 private:
  std::unique_ptr<core::Frame> frame_;
};

// The capture lives in a memfd so each run costs no disk I/O.
int capture_fd() {
  static const int fd = ::memfd_create("pitseg_fuzz_pcap", 0);
  PITSEG_FUZZ_CHECK(fd >= 0);
  return fd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static DropSink sink;
  const int fd = capture_fd();
  PITSEG_FUZZ_CHECK(::ftruncate(fd, 0) == 0);
  PITSEG_FUZZ_CHECK(::pwrite(fd, data, size, 0) == static_cast<ssize_t>(size));

  net::PcapSourceConfig config;
  config.path = "/proc/self/fd/" + std::to_string(fd);
  const bool filtered = size >= 2 && (data[size - 1] & 1U) != 0;
  if (filtered) config.ports = {rsm1::kDefaultMsopPort, rsm1::kDefaultDifopPort};
  std::unique_ptr<net::PcapSource> source;
  try {
    source = std::make_unique<net::PcapSource>(config);
  } catch (const std::runtime_error& e) {
    PITSEG_FUZZ_CHECK(std::string(e.what()).find(config.path) != std::string::npos);
    return 0;
  }
  rsm1::Receiver receiver(rsm1::ReceiverConfig{}, sink);
  net::Datagram d;
  std::uint64_t handed_out = 0;
  while (source->next(d, std::chrono::milliseconds(0)) == net::ReadStatus::kOk) {
    ++handed_out;
    receiver.on_datagram(d);
  }
  receiver.flush();
  const net::SourceStats& s = source->stats();
  PITSEG_FUZZ_CHECK(s.datagrams == handed_out);
  PITSEG_FUZZ_CHECK(s.reassembled <= s.fragments);
  if (!filtered) {
    PITSEG_FUZZ_CHECK(s.frames + s.reassembled == s.datagrams + s.truncated + s.not_ipv4 +
                                                      s.not_udp + s.bad_header + s.other_port +
                                                      s.fragments);
  }
  return 0;
}
