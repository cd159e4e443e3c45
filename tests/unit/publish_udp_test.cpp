// UDP labels over loopback: a whole frame reassembled, every datagram under 1,400 bytes, the
// frame-complete marker, loss and corruption detected, a restart seen as an epoch change, and
// multicast where the host routes it.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

#include "pitseg/drivers/publish/crc32.hpp"
#include "pitseg/drivers/publish/udp_labels.hpp"

namespace pitseg::drivers::publish {
namespace {

std::vector<std::uint8_t> pattern(std::size_t n, std::uint8_t salt) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>((i * 31 + salt) & 0xC3);
  return v;
}

UdpReceiverConfig rx_at(std::uint16_t port) {
  UdpReceiverConfig c;
  c.bind_address = "127.0.0.1";
  c.port = port;
  return c;
}

UdpPublisherConfig tx_to(const std::string& address, std::uint16_t port) {
  UdpPublisherConfig c;
  c.address = address;
  c.port = port;
  return c;
}

// Polls until pred() or 2 s.
template <typename Pred>
void pump(UdpLabelReceiver& r, const UdpLabelReceiver::FrameFn& f, Pred pred,
          const UdpLabelReceiver::StatusFn& s = {}) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!pred() && std::chrono::steady_clock::now() < until) r.poll(20, f, s);
}

TEST(Udp, FrameRoundTripOverLoopback) {
  UdpLabelReceiver rx(rx_at(0));
  UdpLabelPublisher tx(tx_to("127.0.0.1", rx.port()), 77);
  const auto labels = pattern(78'750, 5);
  pitseg_udp_frame_end end{};
  end.flags = PITSEG_FLAG_FALLBACK;
  end.valid_points = 1234;
  EXPECT_EQ(tx.publish_frame(12, end, labels), 60U);  // 59 LABELS + FRAME_END
  pitseg_status st{};
  st.frames_published = 9;
  EXPECT_TRUE(tx.publish_status(9, st));
  std::vector<ReceivedFrame> got;
  std::vector<std::uint8_t> copy;
  std::uint64_t status_published = 0;
  pump(
      rx,
      [&](const ReceivedFrame& f) {
        got.push_back(f);
        copy.assign(f.labels.begin(), f.labels.end());
      },
      [&] { return !got.empty() && status_published != 0; },
      [&](std::uint64_t, const pitseg_status& s) { status_published = s.frames_published; });
  ASSERT_EQ(got.size(), 1U);
  EXPECT_TRUE(got[0].complete);
  EXPECT_TRUE(got[0].crc_ok);
  EXPECT_EQ(got[0].epoch, 77U);
  EXPECT_EQ(got[0].frame_sequence, 12U);
  EXPECT_EQ(got[0].end.total_points, 78'750U);
  EXPECT_EQ(got[0].end.label_datagrams, 59U);
  EXPECT_EQ(got[0].end.valid_points, 1234U);
  EXPECT_EQ(got[0].end.flags, PITSEG_FLAG_FALLBACK);
  EXPECT_EQ(got[0].end.labels_crc32, crc32_update(0, labels));
  EXPECT_EQ(copy, labels);
  EXPECT_EQ(status_published, 9U);
  EXPECT_EQ(tx.stats().datagrams, 61U);
  EXPECT_EQ(tx.stats().send_errors, 0U);
}

TEST(Udp, EveryDatagramIsUnder1400Bytes) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  socklen_t len = sizeof(a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  const int big = 8 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
  UdpLabelPublisher tx(tx_to("127.0.0.1", ntohs(a.sin_port)), 1);
  const auto labels = pattern(157'500, 1);  // a dual-return frame
  tx.publish_frame(0, {}, labels);
  std::size_t count = 0, biggest = 0, label_bytes = 0;
  std::vector<std::uint8_t> buf(65536);
  pollfd p{fd, POLLIN, 0};
  while (poll(&p, 1, 200) > 0) {
    const ssize_t n = recv(fd, buf.data(), buf.size(), 0);
    if (n <= 0) break;
    ++count;
    biggest = std::max(biggest, static_cast<std::size_t>(n));
    Datagram d;
    ASSERT_EQ(decode_datagram({buf.data(), static_cast<std::size_t>(n)}, d), DatagramStatus::kOk);
    label_bytes += d.labels.size();
  }
  close(fd);
  EXPECT_EQ(count, 117U + 1U);  // ceil(157500 / 1352) + FRAME_END
  EXPECT_LT(biggest, 1400U);
  EXPECT_EQ(biggest, 1392U);
  EXPECT_EQ(label_bytes, 157'500U);
}

// Datagrams crafted as the publisher would send them, with faults.
class Injector {
 public:
  explicit Injector(std::uint16_t port) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Injector() { close(fd_); }
  void send(std::span<const std::uint8_t> d) {
    (void)sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof(to_));
  }
  // One frame of n labels in chunks of per; skip: datagram index not sent; flip: corrupt one byte.
  void frame(std::uint64_t epoch, std::uint64_t seq, const std::vector<std::uint8_t>& labels, std::size_t per,
             int skip = -1, int flip = -1) {
    std::vector<std::uint8_t> b(2000);
    std::uint32_t k = 0;
    for (std::size_t first = 0; first < labels.size(); first += per, ++k) {
      const std::size_t n = std::min(per, labels.size() - first);
      const std::size_t len = encode_labels(b, epoch, seq, k, static_cast<std::uint32_t>(first),
                                            {labels.data() + first, n});
      if (static_cast<int>(k) == flip) b[45] ^= 0x01;
      if (static_cast<int>(k) != skip) send({b.data(), len});
    }
    pitseg_udp_frame_end e{};
    e.total_points = static_cast<std::uint32_t>(labels.size());
    e.label_datagrams = k;
    e.labels_crc32 = crc32_update(0, labels);
    send({b.data(), encode_frame_end(b, epoch, seq, e)});
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

TEST(Udp, LossCorruptionGarbageAndRestartAreDetected) {
  UdpLabelReceiver rx(rx_at(0));
  Injector inj(rx.port());
  const auto labels = pattern(10'000, 9);
  inj.frame(1, 100, labels, 1000);            // whole
  inj.frame(1, 101, labels, 1000, 4);         // one datagram lost
  inj.frame(1, 102, labels, 1000, -1, 2);     // one label byte flipped
  const std::uint8_t junk[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
                               22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33};
  inj.send(junk);
  inj.frame(2, 0, labels, 1000);              // a new publisher (epoch 2)
  std::vector<ReceivedFrame> got;
  pump(rx, [&](const ReceivedFrame& f) { got.push_back(f); }, [&] { return got.size() >= 4; });
  ASSERT_EQ(got.size(), 4U);
  EXPECT_TRUE(got[0].complete);
  EXPECT_FALSE(got[1].complete);
  EXPECT_EQ(got[1].datagrams_received, 9U);
  EXPECT_FALSE(got[2].complete);
  EXPECT_FALSE(got[2].crc_ok);
  EXPECT_EQ(got[2].datagrams_received, 10U);
  EXPECT_TRUE(got[3].complete);
  EXPECT_EQ(got[3].epoch, 2U);
  EXPECT_EQ(rx.stats().bad_datagrams, 1U);
  EXPECT_EQ(rx.stats().frames_complete, 2U);
  EXPECT_EQ(rx.stats().frames_incomplete, 2U);
  EXPECT_EQ(rx.stats().epoch_changes, 1U);
}

TEST(Udp, MulticastWhereRouted) {
  const std::string group = "239.255.77.77";
  std::unique_ptr<UdpLabelReceiver> rx;
  try {
    UdpReceiverConfig c;
    c.port = 0;
    c.multicast_group = group;
    c.multicast_interface = "127.0.0.1";
    rx = std::make_unique<UdpLabelReceiver>(c);
  } catch (const std::exception& e) {
    GTEST_SKIP() << "cannot join " << group << " on loopback here: " << e.what();
  }
  UdpPublisherConfig pc;
  pc.address = group;
  pc.port = rx->port();
  pc.multicast_interface = "127.0.0.1";
  UdpLabelPublisher tx(pc, 3);
  const auto labels = pattern(5000, 2);
  tx.publish_frame(1, {}, labels);
  std::vector<ReceivedFrame> got;
  pump(*rx, [&](const ReceivedFrame& f) { got.push_back(f); }, [&] { return !got.empty(); });
  if (got.empty() && tx.stats().send_errors > 0) GTEST_SKIP() << "no multicast route on this host";
  ASSERT_EQ(got.size(), 1U);
  EXPECT_TRUE(got[0].complete);
}

TEST(Udp, BadConfigurationNamesTheAddress) {
  try {
    UdpLabelPublisher tx(tx_to("not-an-ip", 7700), 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not-an-ip:7700"), std::string::npos) << e.what();
  }
  UdpPublisherConfig c;
  c.max_datagram = 1400;
  EXPECT_THROW(UdpLabelPublisher(c, 1), std::invalid_argument);
}

}  // namespace
}  // namespace pitseg::drivers::publish
