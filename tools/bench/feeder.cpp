#include "bench/feeder.hpp"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>

#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/can/cannelloni.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/net/udp_source.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"

namespace pitseg::bench {
namespace {

namespace fs = std::filesystem;
namespace net = drivers::net;

constexpr std::int64_t kFramePeriodNs = 100'000'000;

// Nav items with their recording time (ns): GPCHC lines (by their GPS time) or candump frames.
struct NavItem {
  std::int64_t t_ns = 0;
  std::string line;              // serial bytes
  drivers::can::CanFrame frame;  // CAN
};

struct LineTime final : drivers::cgi610::NavSink {
  std::int64_t utc_us = 0;
  void on_sample(const drivers::cgi610::NavSample& s) noexcept override { utc_us = s.utc_us; }
};

std::vector<NavItem> load_nav(const FeedConfig& c) {
  std::vector<NavItem> items;
  if (c.pty != nullptr) {
    const fs::path p = c.recording / "nav.gpchc";
    std::ifstream in(p, std::ios::binary);
    if (!in) throw std::runtime_error(p.string() + ": cannot open");
    LineTime t;
    drivers::cgi610::StreamParser parser({}, t);
    std::string line;
    while (std::getline(in, line)) {
      line += '\n';
      parser.feed({reinterpret_cast<const std::uint8_t*>(line.data()), line.size()});
      items.push_back({t.utc_us * 1000, line, {}});
    }
  } else if (c.cannelloni_port != 0) {
    const fs::path p = c.recording / "nav.candump.log";
    std::ifstream in(p);
    if (!in) throw std::runtime_error(p.string() + ": cannot open");
    std::string line;
    while (std::getline(in, line)) {
      drivers::can::CanFrame f;
      if (drivers::can::parse_candump_line(line, f) != drivers::can::CandumpLine::kFrame) continue;
      items.push_back({f.stamp_ns, {}, f});
    }
  }
  return items;
}

// First and last pcap stamps of MSOP packets (ns): one fast pass.
std::pair<std::int64_t, std::int64_t> lidar_extent(const fs::path& pcap) {
  net::PcapSource src({pcap.string(), {}, 0.0});
  net::Datagram d;
  std::int64_t first = 0, last = 0;
  bool any = false;
  while (src.next(d, std::chrono::milliseconds(0)) == net::ReadStatus::kOk) {
    if (msop_time_us(d.payload) == 0) continue;
    if (!any) first = d.stamp_ns;
    any = true;
    last = d.stamp_ns;
  }
  if (!any) throw std::runtime_error(pcap.string() + ": no MSOP packets");
  return {first, last};
}

}  // namespace

Pty::Pty() {
  char name[128] = {};
  if (::openpty(&master_, &slave_, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
  slave_path_ = name;
  // Non-blocking: a daemon that stopped reading (or died) must not block the bench; such a write
  // fails and is counted.
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  termios t{};
  ::tcgetattr(slave_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(slave_, TCSANOW, &t);
}

Pty::~Pty() {
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

bool Pty::write_all(const std::string& s) const {
  std::size_t done = 0;
  int full = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(master_, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EAGAIN && ++full < 20) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::uint16_t free_udp_port() {
  net::UdpSourceConfig c;
  c.bind_address = "127.0.0.1";
  c.ports = {0};
  net::UdpSource s(c);
  return s.bound_ports().at(0);
}

std::int64_t real_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t mono_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

void FrameLog::add(const SentFrame& f) {
  const std::lock_guard<std::mutex> lock(m_);
  by_stamp_[f.stamp_us] = frames_.size();
  frames_.push_back(f);
}

void FrameLog::touch_last(std::int64_t real_ns, double t_s) {
  const std::lock_guard<std::mutex> lock(m_);
  if (frames_.empty()) return;
  frames_.back().last_sent_real_ns = real_ns;
  frames_.back().t_s = t_s;
}

std::optional<SentFrame> FrameLog::find(std::int64_t stamp_us, std::int64_t tolerance_us) const {
  const std::lock_guard<std::mutex> lock(m_);
  auto best = by_stamp_.end();
  std::int64_t best_d = std::numeric_limits<std::int64_t>::max();
  auto it = by_stamp_.lower_bound(stamp_us);
  for (int i = 0; i < 2; ++i) {
    if (it != by_stamp_.end()) {
      const std::int64_t d = std::abs(it->first - stamp_us);
      if (d < best_d) {
        best_d = d;
        best = it;
      }
    }
    if (it == by_stamp_.begin()) break;
    --it;
  }
  if (best == by_stamp_.end() || best_d > tolerance_us) return std::nullopt;
  return frames_[best->second];
}

std::vector<SentFrame> FrameLog::frames() const {
  const std::lock_guard<std::mutex> lock(m_);
  return frames_;
}

std::size_t FrameLog::size() const {
  const std::lock_guard<std::mutex> lock(m_);
  return frames_.size();
}

double recording_span_s(const fs::path& recording) {
  const auto [first_ns, last_ns] = lidar_extent(recording / "lidar.pcap");
  return static_cast<double>(((last_ns - first_ns) / kFramePeriodNs + 1) * kFramePeriodNs) * 1e-9;
}

FeedResult feed_recording(const FeedConfig& c, const std::atomic<bool>* stop) {
  FeedResult r;
  const fs::path pcap = c.recording / "lidar.pcap";
  if (!fs::exists(pcap)) throw std::runtime_error(pcap.string() + ": no such file");
  if (c.duration_s > 0.0 && c.pty == nullptr && c.cannelloni_port != 0) {
    throw std::runtime_error("looping a recording (--duration) needs serial navigation (nav.gpchc): CAN epochs "
                             "carry their GPS time inside the frames and are not re-encoded");
  }
  const std::vector<NavItem> nav = load_nav(c);
  const auto [first_ns, last_ns] = lidar_extent(pcap);
  const std::int64_t span_ns = ((last_ns - first_ns) / kFramePeriodNs + 1) * kFramePeriodNs;
  r.span_s = static_cast<double>(span_ns) * 1e-9;
  const std::uint32_t loops =
      c.duration_s > 0.0 ? static_cast<std::uint32_t>(std::max(1.0, std::ceil(c.duration_s * c.speed / r.span_s))) : 1U;

  net::UdpSender udp;
  std::uint32_t dst = 0;
  if (!net::parse_ipv4(c.address, dst)) throw std::runtime_error("bench: bad address " + c.address);
  std::unique_ptr<drivers::can::CannelloniSender> can;
  if (c.cannelloni_port != 0) {
    can = std::make_unique<drivers::can::CannelloniSender>(
        drivers::can::CannelloniSenderConfig{c.cannelloni_address, c.cannelloni_port});
  }
  LidarFaultChain chain(c.faults, c.seed);
  std::vector<Packet> out;
  bool anchored = false;
  std::int64_t t0 = 0, wall0 = 0;
  double last_progress = -1.0;
  auto play_time = [&]() { return anchored ? static_cast<double>(mono_now_ns() - wall0) * 1e-9 : 0.0; };
  auto wait_for = [&](std::int64_t t_ns) {
    if (!anchored) {
      anchored = true;
      t0 = t_ns;
      wall0 = mono_now_ns();
      if (c.log != nullptr) c.log->start_mono_ns.store(wall0);
    }
    const auto due = std::chrono::steady_clock::time_point(
        std::chrono::nanoseconds(wall0 + static_cast<std::int64_t>(static_cast<double>(t_ns - t0) / c.speed)));
    std::this_thread::sleep_until(due);  // steady_clock is CLOCK_MONOTONIC on Linux
    if (c.progress) {
      const double t = play_time();
      if (t - last_progress >= 0.1) {
        last_progress = t;
        c.progress(t);
      }
    }
  };
  auto over = [&] {
    return (stop != nullptr && stop->load()) || (c.duration_s > 0.0 && anchored && play_time() >= c.duration_s);
  };
  std::size_t next_nav = 0;
  std::uint32_t loop = 0;
  std::int64_t cur_stamp = 0;
  auto send_nav_until = [&](std::int64_t t_ns) {
    const std::int64_t shift = std::int64_t{loop} * span_ns;
    while (next_nav < nav.size() && nav[next_nav].t_ns + shift <= t_ns) {
      const NavItem& n = nav[next_nav++];
      // Loops: the first pass keeps the lead-in, the last the tail; between them only one span.
      if (loop > 0 && n.t_ns < first_ns) continue;
      if (loop + 1 < loops && n.t_ns >= first_ns + span_ns) {
        next_nav = nav.size();
        break;
      }
      wait_for(n.t_ns + shift);
      const double t = play_time();
      if (c.pty != nullptr) {
        std::string line = loop > 0 ? gpchc_shift_time(n.line, static_cast<double>(shift) * 1e-9) : n.line;
        if (loop > 0 && line.back() != '\n') line += '\n';
        const std::optional<std::string> faulted = apply_nav_faults(c.faults, line, t);
        if (!faulted) {
          ++r.nav_dropped;
          continue;
        }
        if (!c.pty->write_all(*faulted)) ++r.nav_write_errors;
      }
      if (can) {
        if (drop_can_frame(c.faults, t)) {
          ++r.nav_dropped;
          continue;
        }
        if (!can->send({&n.frame, 1})) ++r.nav_write_errors;
      }
      ++r.nav_items;
    }
  };
  auto send_out = [&] {
    for (const Packet& p : out) {
      if (!udp.send(dst, p.msop ? c.msop_port : c.difop_port, p.bytes)) ++r.send_errors;
      ++r.datagrams;
    }
    out.clear();
  };
  for (loop = 0; loop < loops && !over(); ++loop) {
    ++r.loops;
    next_nav = 0;
    const std::int64_t shift_ns = std::int64_t{loop} * span_ns;
    const std::int64_t shift_us = shift_ns / 1000;
    net::PcapSource src({pcap.string(), {}, 0.0});
    net::Datagram d;
    std::uint16_t last_psn = 0;
    bool first_of_loop = true;
    while (!over() && src.next(d, std::chrono::milliseconds(0)) == net::ReadStatus::kOk) {
      send_nav_until(d.stamp_ns + shift_ns);
      wait_for(d.stamp_ns + shift_ns);
      const double t = play_time();
      Packet p;
      p.bytes.assign(d.payload.begin(), d.payload.end());
      const std::int64_t orig_us = msop_time_us(p.bytes);
      p.msop = orig_us != 0;
      drivers::rsm1::MsopHeader h;
      const bool header_ok = p.msop && drivers::rsm1::decode_msop_header(p.bytes, h) == drivers::rsm1::MsopStatus::kOk;
      if (p.msop && shift_us != 0) (void)shift_msop_time(p.bytes, shift_us);
      if (header_ok && (h.psn < last_psn || first_of_loop)) {
        first_of_loop = false;
        ++r.frames;
        SentFrame f;
        f.orig_stamp_us = orig_us;
        f.stamp_us = orig_us + shift_us + clock_offset_us(c.faults, t);
        f.loop = loop;
        if (c.log != nullptr) c.log->add(f);
        cur_stamp = f.stamp_us;
        r.last_sent_ns[cur_stamp] = 0;
      }
      if (header_ok) last_psn = h.psn;
      chain.process(std::move(p), t, out);
      send_out();
      if (header_ok && !r.last_sent_ns.empty()) {
        const std::int64_t now = real_now_ns();
        r.last_sent_ns[cur_stamp] = now;
        if (c.log != nullptr) c.log->touch_last(now, t);
      }
    }
    if (!src.error().empty() && src.stats().datagrams == 0) throw std::runtime_error(pcap.string() + ": " + src.error());
  }
  chain.flush(out);
  send_out();
  if (loop > 0) --loop;
  if (!(stop != nullptr && stop->load()) && !(c.duration_s > 0.0)) send_nav_until(std::numeric_limits<std::int64_t>::max() / 2);
  r.played_s = play_time();
  r.lidar_faults = chain.counts();
  return r;
}

}  // namespace pitseg::bench
