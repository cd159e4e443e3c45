#pragma once
// Test helper: plays a recording folder to a daemon the way the HIL bench will (issue 8): MSOP/
// DIFOP over UDP at the packet pace of the pcap timestamps, navigation as serial bytes into a
// pseudo-terminal (nav.gpchc) or as CAN frames in cannelloni datagrams (nav.candump.log), both on
// one clock. Loopback only. Records when it sent the last packet of each frame.

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/can/cannelloni.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/net/udp_source.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"

namespace pitseg::test {

// A pty: the feeder writes the master, the daemon opens the slave by its path.
struct Pty {
  Pty() {
    char name[128] = {};
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    slave_path = name;
    termios t{};
    ::tcgetattr(slave, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(slave, TCSANOW, &t);
  }
  ~Pty() {
    if (slave >= 0) ::close(slave);
    if (master >= 0) ::close(master);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  bool write_all(const std::string& s) const {
    std::size_t done = 0;
    while (done < s.size()) {
      const ssize_t n = ::write(master, s.data() + done, s.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return true;
  }
  int master = -1;
  int slave = -1;
  std::string slave_path;
};

// A UDP port free right now (bound to port 0, read back, released).
inline std::uint16_t free_udp_port() {
  drivers::net::UdpSourceConfig c;
  c.bind_address = "127.0.0.1";
  c.ports = {0};
  drivers::net::UdpSource s(c);
  return s.bound_ports().at(0);
}

struct FeedConfig {
  std::filesystem::path recording;
  std::uint16_t msop_port = 6699;
  std::uint16_t difop_port = 7788;
  const Pty* pty = nullptr;            // serial nav into this pty (nav.gpchc)
  std::uint16_t cannelloni_port = 0;   // or CAN nav to this port (nav.candump.log)
  double speed = 1.0;
};

struct FeedResult {
  std::uint64_t datagrams = 0;
  std::uint64_t nav_items = 0;
  std::uint64_t frames = 0;                            // MSOP psn wraps seen + 1
  std::map<std::int64_t, std::int64_t> last_sent_ns;   // frame stamp (first packet µs) -> CLOCK_REALTIME of its last packet
};

namespace detail {

// Nav items with their recording time (ns): GPCHC lines (by their GPS time) or candump frames.
struct NavItem {
  std::int64_t t_ns = 0;
  std::string line;                  // serial bytes
  drivers::can::CanFrame frame;      // CAN
};

struct LineTime final : drivers::cgi610::NavSink {
  std::int64_t utc_us = 0;
  void on_sample(const drivers::cgi610::NavSample& s) noexcept override { utc_us = s.utc_us; }
};

inline std::vector<NavItem> load_nav(const FeedConfig& c) {
  std::vector<NavItem> items;
  if (c.pty != nullptr) {
    std::ifstream in(c.recording / "nav.gpchc", std::ios::binary);
    LineTime t;
    drivers::cgi610::StreamParser p({}, t);
    std::string line;
    while (std::getline(in, line)) {
      line += '\n';
      p.feed({reinterpret_cast<const std::uint8_t*>(line.data()), line.size()});
      items.push_back({t.utc_us * 1000, line, {}});
    }
  } else if (c.cannelloni_port != 0) {
    std::ifstream in(c.recording / "nav.candump.log");
    std::string line;
    while (std::getline(in, line)) {
      drivers::can::CanFrame f;
      if (drivers::can::parse_candump_line(line, f) != drivers::can::CandumpLine::kFrame) continue;
      items.push_back({f.stamp_ns, {}, f});
    }
  }
  return items;
}

}  // namespace detail

// Plays the whole recording; stop (optional) ends it early.
inline FeedResult feed_recording(const FeedConfig& c, const std::atomic<bool>* stop = nullptr) {
  namespace net = drivers::net;
  FeedResult r;
  const std::vector<detail::NavItem> nav = detail::load_nav(c);
  std::size_t next_nav = 0;
  net::PcapSource src({(c.recording / "lidar.pcap").string(), {}, 0.0});
  net::UdpSender udp;
  std::unique_ptr<drivers::can::CannelloniSender> can;
  if (c.cannelloni_port != 0) can = std::make_unique<drivers::can::CannelloniSender>(
                                   drivers::can::CannelloniSenderConfig{"127.0.0.1", c.cannelloni_port});
  net::Datagram d;
  bool anchored = false;
  std::int64_t t0 = 0;
  std::chrono::steady_clock::time_point wall0;
  auto wait_for = [&](std::int64_t t_ns) {
    if (!anchored) {
      anchored = true;
      t0 = t_ns;
      wall0 = std::chrono::steady_clock::now();
    }
    const auto due = wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(t_ns - t0) / c.speed));
    std::this_thread::sleep_until(due);
  };
  auto send_nav_until = [&](std::int64_t t_ns) {
    while (next_nav < nav.size() && nav[next_nav].t_ns <= t_ns) {
      const detail::NavItem& n = nav[next_nav++];
      wait_for(n.t_ns);
      if (c.pty != nullptr) (void)c.pty->write_all(n.line);
      if (can) (void)can->send({&n.frame, 1});
      ++r.nav_items;
    }
  };
  std::int64_t frame_stamp = 0;
  std::uint16_t last_psn = 0;
  while (src.next(d, std::chrono::milliseconds(0)) == net::ReadStatus::kOk) {
    if (stop != nullptr && stop->load()) break;
    send_nav_until(d.stamp_ns);
    wait_for(d.stamp_ns);
    const bool msop = d.dst_port == 6699;
    (void)udp.send(0x7F000001U, msop ? c.msop_port : c.difop_port, d.payload);
    ++r.datagrams;
    drivers::rsm1::MsopHeader h;
    if (msop && drivers::rsm1::decode_msop_header(d.payload, h) == drivers::rsm1::MsopStatus::kOk) {
      if (h.psn < last_psn || r.frames == 0) {
        ++r.frames;
        frame_stamp = h.time_us();
      }
      last_psn = h.psn;
      timespec ts{};
      clock_gettime(CLOCK_REALTIME, &ts);
      r.last_sent_ns[frame_stamp] = std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
    }
  }
  send_nav_until(std::numeric_limits<std::int64_t>::max() / 2);
  return r;
}

}  // namespace pitseg::test
