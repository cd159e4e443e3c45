#include "pitseg/drivers/publish/udp_labels.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "pitseg/drivers/publish/crc32.hpp"

namespace pitseg::drivers::publish {

namespace {

constexpr std::size_t kHeader = sizeof(pitseg_udp_header);
constexpr std::size_t kPrefix = sizeof(pitseg_udp_labels);
constexpr std::size_t kBatch = 64;

pitseg_udp_header make_header(std::uint8_t type, std::uint64_t epoch, std::uint64_t seq,
                              std::uint32_t index, std::size_t payload) noexcept {
  pitseg_udp_header h{};
  h.magic = PITSEG_UDP_MAGIC;
  h.version = PITSEG_UDP_VERSION;
  h.type = type;
  h.header_size = static_cast<std::uint16_t>(kHeader);
  h.writer_epoch = epoch;
  h.frame_sequence = seq;
  h.datagram_index = index;
  h.payload_size = static_cast<std::uint16_t>(payload);
  return h;
}

bool parse_ip(const std::string& text, in_addr& out) { return inet_pton(AF_INET, text.c_str(), &out) == 1; }

bool is_multicast(const in_addr& a) noexcept { return (ntohl(a.s_addr) >> 28) == 0xE; }

std::string errno_text() { return std::strerror(errno); }

}  // namespace

std::size_t encode_labels(std::span<std::uint8_t> out, std::uint64_t epoch, std::uint64_t frame_sequence,
                          std::uint32_t datagram_index, std::uint32_t first_point,
                          std::span<const std::uint8_t> labels) noexcept {
  const std::size_t n = std::min<std::size_t>(labels.size(), 0xFFFF - kPrefix);
  const std::size_t total = kHeader + kPrefix + n;
  if (out.size() < total) return 0;
  const pitseg_udp_header h = make_header(PITSEG_UDP_LABELS, epoch, frame_sequence, datagram_index, kPrefix + n);
  pitseg_udp_labels p{};
  p.first_point = first_point;
  p.point_count = static_cast<std::uint32_t>(n);
  std::memcpy(out.data(), &h, kHeader);
  std::memcpy(out.data() + kHeader, &p, kPrefix);
  if (n > 0) std::memcpy(out.data() + kHeader + kPrefix, labels.data(), n);
  return total;
}

std::size_t encode_frame_end(std::span<std::uint8_t> out, std::uint64_t epoch, std::uint64_t frame_sequence,
                             const pitseg_udp_frame_end& end) noexcept {
  const std::size_t total = kHeader + sizeof(end);
  if (out.size() < total) return 0;
  const pitseg_udp_header h =
      make_header(PITSEG_UDP_FRAME_END, epoch, frame_sequence, end.label_datagrams, sizeof(end));
  std::memcpy(out.data(), &h, kHeader);
  std::memcpy(out.data() + kHeader, &end, sizeof(end));
  return total;
}

std::size_t encode_status(std::span<std::uint8_t> out, std::uint64_t epoch, std::uint64_t frames_published,
                          const pitseg_status& status) noexcept {
  const std::size_t total = kHeader + sizeof(status);
  if (out.size() < total) return 0;
  const pitseg_udp_header h = make_header(PITSEG_UDP_STATUS, epoch, frames_published, 0, sizeof(status));
  std::memcpy(out.data(), &h, kHeader);
  std::memcpy(out.data() + kHeader, &status, sizeof(status));
  return total;
}

const char* to_string(DatagramStatus s) noexcept {
  switch (s) {
    case DatagramStatus::kOk: return "ok";
    case DatagramStatus::kTooShort: return "too short";
    case DatagramStatus::kBadMagic: return "bad magic";
    case DatagramStatus::kBadVersion: return "bad version";
    case DatagramStatus::kBadType: return "bad type";
    case DatagramStatus::kBadPayload: return "bad payload";
  }
  return "?";
}

DatagramStatus decode_datagram(std::span<const std::uint8_t> bytes, Datagram& out) noexcept {
  if (bytes.size() < kHeader) return DatagramStatus::kTooShort;
  std::memcpy(&out.header, bytes.data(), kHeader);
  const pitseg_udp_header& h = out.header;
  if (h.magic != PITSEG_UDP_MAGIC) return DatagramStatus::kBadMagic;
  if (h.version != PITSEG_UDP_VERSION) return DatagramStatus::kBadVersion;
  if (h.header_size < kHeader) return DatagramStatus::kBadPayload;
  if (bytes.size() < std::size_t{h.header_size} + h.payload_size) return DatagramStatus::kTooShort;
  const std::span<const std::uint8_t> payload = bytes.subspan(h.header_size, h.payload_size);
  switch (h.type) {
    case PITSEG_UDP_LABELS:
      if (payload.size() < kPrefix) return DatagramStatus::kBadPayload;
      std::memcpy(&out.labels_prefix, payload.data(), kPrefix);
      if (out.labels_prefix.point_count != payload.size() - kPrefix) return DatagramStatus::kBadPayload;
      out.labels = payload.subspan(kPrefix);
      return DatagramStatus::kOk;
    case PITSEG_UDP_FRAME_END:
      if (payload.size() < sizeof(out.end)) return DatagramStatus::kBadPayload;
      std::memcpy(&out.end, payload.data(), sizeof(out.end));
      out.labels = {};
      return DatagramStatus::kOk;
    case PITSEG_UDP_STATUS:
      if (payload.size() < sizeof(out.status)) return DatagramStatus::kBadPayload;
      std::memcpy(&out.status, payload.data(), sizeof(out.status));
      out.labels = {};
      return DatagramStatus::kOk;
    default:
      return DatagramStatus::kBadType;
  }
}

// ---- publisher ------------------------------------------------------------------------------

struct UdpLabelPublisher::Impl {
  int fd = -1;
  sockaddr_in dest{};
  std::uint64_t epoch = 0;
  std::size_t max_datagram = PITSEG_UDP_DEFAULT_DATAGRAM;
  std::vector<std::uint8_t> buffers;  // kBatch datagrams of max_datagram bytes
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msgs{};

  ~Impl() {
    if (fd >= 0) close(fd);
  }

  std::uint8_t* buffer(std::size_t i) noexcept { return buffers.data() + i * max_datagram; }

  // Sends the first count prepared datagrams; returns how many went out.
  std::size_t flush(std::size_t count, UdpPublisherStats& stats) noexcept {
    std::size_t sent = 0;
    while (sent < count) {
      const int r = sendmmsg(fd, msgs.data() + sent, static_cast<unsigned>(count - sent), MSG_DONTWAIT);
      if (r < 0) {
        if (errno == EINTR) continue;
        ++stats.send_errors;  // this datagram is dropped; try the rest
        ++sent;
        continue;
      }
      for (int i = 0; i < r; ++i) stats.bytes += msgs[sent + static_cast<std::size_t>(i)].msg_len;
      stats.datagrams += static_cast<std::uint64_t>(r);
      sent += static_cast<std::size_t>(r);
    }
    return sent;
  }

  void prepare(std::size_t i, std::size_t len) noexcept {
    iov[i].iov_base = buffer(i);
    iov[i].iov_len = len;
    msghdr& m = msgs[i].msg_hdr;
    m = msghdr{};
    m.msg_name = &dest;
    m.msg_namelen = sizeof(dest);
    m.msg_iov = &iov[i];
    m.msg_iovlen = 1;
    msgs[i].msg_len = 0;
  }
};

UdpLabelPublisher::UdpLabelPublisher(const UdpPublisherConfig& c, std::uint64_t writer_epoch)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  const std::string where = "UDP output " + c.address + ":" + std::to_string(c.port);
  if (c.max_datagram < 64 || c.max_datagram >= PITSEG_UDP_MAX_DATAGRAM) {
    throw std::invalid_argument(where + ": max_datagram must be 64..1399 bytes");
  }
  s.max_datagram = c.max_datagram;
  s.epoch = writer_epoch;
  s.dest.sin_family = AF_INET;
  s.dest.sin_port = htons(c.port);
  if (!parse_ip(c.address, s.dest.sin_addr)) throw std::invalid_argument(where + ": not an IPv4 address");
  s.fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (s.fd < 0) throw std::runtime_error(where + ": socket: " + errno_text());
  if (c.send_buffer_bytes > 0) {
    (void)setsockopt(s.fd, SOL_SOCKET, SO_SNDBUF, &c.send_buffer_bytes, sizeof(c.send_buffer_bytes));
  }
  if (is_multicast(s.dest.sin_addr)) {
    const int ttl = std::clamp(c.ttl, 0, 255);
    const unsigned char loop = c.multicast_loop ? 1 : 0;
    if (setsockopt(s.fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl)) != 0 ||
        setsockopt(s.fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof(loop)) != 0) {
      throw std::runtime_error(where + ": multicast options: " + errno_text());
    }
    if (!c.multicast_interface.empty()) {
      in_addr ifa{};
      if (!parse_ip(c.multicast_interface, ifa)) {
        throw std::invalid_argument(where + ": multicast_interface is not an IPv4 address");
      }
      if (setsockopt(s.fd, IPPROTO_IP, IP_MULTICAST_IF, &ifa, sizeof(ifa)) != 0) {
        throw std::runtime_error(where + ": multicast interface " + c.multicast_interface + ": " + errno_text());
      }
    }
  }
  s.buffers.assign(kBatch * s.max_datagram, 0);
}

UdpLabelPublisher::~UdpLabelPublisher() = default;

std::size_t UdpLabelPublisher::publish_frame(std::uint64_t seq, pitseg_udp_frame_end end,
                                             std::span<const std::uint8_t> labels) noexcept {
  Impl& s = *impl_;
  const std::size_t per = labels_per_datagram(s.max_datagram);
  const std::size_t n = std::min<std::size_t>(labels.size(), std::numeric_limits<std::uint32_t>::max());
  const std::size_t datagrams = (n + per - 1) / per;
  std::size_t pending = 0, sent = 0;
  std::uint32_t crc = 0;
  for (std::size_t d = 0; d < datagrams; ++d) {
    const std::size_t first = d * per;
    const std::span<const std::uint8_t> chunk = labels.subspan(first, std::min(per, n - first));
    crc = crc32_update(crc, chunk);
    const std::size_t len = encode_labels({s.buffer(pending), s.max_datagram}, s.epoch, seq,
                                          static_cast<std::uint32_t>(d), static_cast<std::uint32_t>(first), chunk);
    s.prepare(pending, len);
    if (++pending == kBatch) {
      sent += s.flush(pending, stats_);
      pending = 0;
    }
  }
  end.total_points = static_cast<std::uint32_t>(n);
  end.label_datagrams = static_cast<std::uint32_t>(datagrams);
  end.labels_crc32 = crc;
  const std::size_t len = encode_frame_end({s.buffer(pending), s.max_datagram}, s.epoch, seq, end);
  s.prepare(pending, len);
  ++pending;
  sent += s.flush(pending, stats_);
  ++stats_.frames;
  return sent;
}

bool UdpLabelPublisher::publish_status(std::uint64_t frames_published, const pitseg_status& status) noexcept {
  Impl& s = *impl_;
  const std::size_t len = encode_status({s.buffer(0), s.max_datagram}, s.epoch, frames_published, status);
  if (len == 0) return false;
  const ssize_t r = sendto(s.fd, s.buffer(0), len, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&s.dest),
                           sizeof(s.dest));
  if (r < 0) {
    ++stats_.send_errors;
    return false;
  }
  ++stats_.status_messages;
  ++stats_.datagrams;
  stats_.bytes += static_cast<std::uint64_t>(r);
  return true;
}

// ---- receiver -------------------------------------------------------------------------------

namespace {

struct Assembly {
  bool used = false;
  std::uint64_t epoch = 0;
  std::uint64_t seq = 0;
  std::uint32_t points = 0;  // highest label index + 1 seen
  std::uint32_t datagrams = 0;
  std::vector<std::uint8_t> labels;
  std::vector<std::uint8_t> seen;  // per datagram index
  std::uint64_t age = 0;           // insertion order
};

}  // namespace

struct UdpLabelReceiver::Impl {
  int fd = -1;
  std::uint16_t port = 0;
  std::uint32_t max_points = 0;
  std::vector<Assembly> frames;
  std::uint64_t clock = 0;
  std::uint64_t epoch = 0;
  std::vector<std::uint8_t> buffer = std::vector<std::uint8_t>(65536);

  ~Impl() {
    if (fd >= 0) close(fd);
  }

  Assembly* find(std::uint64_t ep, std::uint64_t seq) noexcept {
    for (auto& a : frames) {
      if (a.used && a.epoch == ep && a.seq == seq) return &a;
    }
    return nullptr;
  }
  Assembly& take(std::uint64_t ep, std::uint64_t seq, const FrameFn& on_frame, UdpReceiverStats& st) {
    Assembly* oldest = &frames[0];
    for (auto& a : frames) {
      if (!a.used) {
        oldest = &a;
        break;
      }
      if (a.age < oldest->age) oldest = &a;
    }
    if (oldest->used) give_up(*oldest, on_frame, st);
    Assembly& a = *oldest;
    a.used = true;
    a.epoch = ep;
    a.seq = seq;
    a.points = 0;
    a.datagrams = 0;
    a.age = ++clock;
    std::fill(a.labels.begin(), a.labels.end(), std::uint8_t{0});
    std::fill(a.seen.begin(), a.seen.end(), std::uint8_t{0});
    return a;
  }
  void give_up(Assembly& a, const FrameFn& on_frame, UdpReceiverStats& st) {
    ++st.frames_abandoned;
    ReceivedFrame f;
    f.epoch = a.epoch;
    f.frame_sequence = a.seq;
    f.labels = {a.labels.data(), a.points};
    f.datagrams_received = a.datagrams;
    f.end.total_points = a.points;
    a.used = false;
    if (on_frame) on_frame(f);
  }
};

UdpLabelReceiver::UdpLabelReceiver(const UdpReceiverConfig& c) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  const std::string where = "UDP input " + c.bind_address + ":" + std::to_string(c.port);
  in_addr bind_ip{};
  if (!parse_ip(c.bind_address, bind_ip)) throw std::invalid_argument(where + ": not an IPv4 address");
  s.fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (s.fd < 0) throw std::runtime_error(where + ": socket: " + errno_text());
  const int one = 1;
  (void)setsockopt(s.fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (c.receive_buffer_bytes > 0) {
    (void)setsockopt(s.fd, SOL_SOCKET, SO_RCVBUF, &c.receive_buffer_bytes, sizeof(c.receive_buffer_bytes));
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(c.port);
  a.sin_addr = bind_ip;
  if (!c.multicast_group.empty()) a.sin_addr.s_addr = htonl(INADDR_ANY);
  if (bind(s.fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
    throw std::runtime_error(where + ": bind: " + errno_text());
  }
  if (!c.multicast_group.empty()) {
    ip_mreq m{};
    if (!parse_ip(c.multicast_group, m.imr_multiaddr)) {
      throw std::invalid_argument(where + ": multicast_group is not an IPv4 address");
    }
    m.imr_interface.s_addr = htonl(INADDR_ANY);
    if (!c.multicast_interface.empty() && !parse_ip(c.multicast_interface, m.imr_interface)) {
      throw std::invalid_argument(where + ": multicast_interface is not an IPv4 address");
    }
    if (setsockopt(s.fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof(m)) != 0) {
      throw std::runtime_error(where + ": join " + c.multicast_group + ": " + errno_text());
    }
  }
  socklen_t len = sizeof(a);
  if (getsockname(s.fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) s.port = ntohs(a.sin_port);
  s.max_points = c.max_points;
  s.frames.resize(std::max<std::size_t>(c.frames_in_flight, 1));
  const std::size_t max_datagrams = c.max_points / 16 + 1;  // 64-byte datagrams carry 24 labels
  for (auto& f : s.frames) {
    f.labels.assign(c.max_points, 0);
    f.seen.assign(max_datagrams, 0);
  }
}

UdpLabelReceiver::~UdpLabelReceiver() = default;

std::uint16_t UdpLabelReceiver::port() const noexcept { return impl_->port; }

std::size_t UdpLabelReceiver::poll(int timeout_ms, const FrameFn& on_frame, const StatusFn& on_status) {
  Impl& s = *impl_;
  pollfd p{s.fd, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r <= 0) return 0;
  std::size_t handled = 0;
  for (;;) {
    const ssize_t n = recv(s.fd, s.buffer.data(), s.buffer.size(), MSG_DONTWAIT);
    if (n < 0) break;
    ++handled;
    ++stats_.datagrams;
    Datagram d;
    if (decode_datagram({s.buffer.data(), static_cast<std::size_t>(n)}, d) != DatagramStatus::kOk) {
      ++stats_.bad_datagrams;
      continue;
    }
    const std::uint64_t ep = d.header.writer_epoch;
    if (ep != s.epoch) {
      if (s.epoch != 0) ++stats_.epoch_changes;
      s.epoch = ep;
    }
    if (d.header.type == PITSEG_UDP_STATUS) {
      ++stats_.status_messages;
      if (on_status) on_status(ep, d.status);
      continue;
    }
    const std::uint64_t seq = d.header.frame_sequence;
    Assembly* a = s.find(ep, seq);
    if (d.header.type == PITSEG_UDP_LABELS) {
      const std::uint64_t first = d.labels_prefix.first_point;
      if (first + d.labels.size() > s.max_points) {
        ++stats_.out_of_range;
        continue;
      }
      if (a == nullptr) a = &s.take(ep, seq, on_frame, stats_);
      const std::uint32_t idx = d.header.datagram_index;
      if (idx < a->seen.size() && a->seen[idx] == 0) {
        a->seen[idx] = 1;
        ++a->datagrams;
      }
      std::copy(d.labels.begin(), d.labels.end(), a->labels.begin() + static_cast<std::ptrdiff_t>(first));
      a->points = std::max(a->points, static_cast<std::uint32_t>(first + d.labels.size()));
      continue;
    }
    // FRAME_END: hand the frame over.
    if (d.end.total_points > s.max_points) {
      ++stats_.out_of_range;
      continue;
    }
    if (a == nullptr) a = &s.take(ep, seq, on_frame, stats_);
    ReceivedFrame f;
    f.epoch = ep;
    f.frame_sequence = seq;
    f.end = d.end;
    f.labels = {a->labels.data(), d.end.total_points};
    f.datagrams_received = a->datagrams;
    f.crc_ok = crc32_update(0, f.labels) == d.end.labels_crc32;
    f.complete = f.crc_ok && a->datagrams == d.end.label_datagrams;
    if (f.complete) {
      ++stats_.frames_complete;
    } else {
      ++stats_.frames_incomplete;
    }
    a->used = false;
    on_frame(f);
  }
  return handled;
}

}  // namespace pitseg::drivers::publish
