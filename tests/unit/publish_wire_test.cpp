// The output wire formats byte for byte (docs/outputs.md): golden UDP datagrams, the shared-memory
// header as a reader in another language sees it, the CRC, and decoder rejections.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <vector>

#include "pitseg/drivers/publish/crc32.hpp"
#include "pitseg/drivers/publish/shm_writer.hpp"
#include "pitseg/drivers/publish/udp_labels.hpp"
#include "pitseg/drivers/publish/wire.h"

namespace pitseg::drivers::publish {
namespace {

std::string hex(std::span<const std::uint8_t> b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (i > 0) s += ' ';
    s += d[b[i] >> 4];
    s += d[b[i] & 15];
  }
  return s;
}

TEST(PublishWire, Crc32IsZlibs) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32_update(0, {reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}), 0xCBF43926U);
  EXPECT_EQ(crc32_update(0, {}), 0U);
  // Continuation equals one pass.
  const auto* p = reinterpret_cast<const std::uint8_t*>(check.data());
  EXPECT_EQ(crc32_update(crc32_update(0, {p, 4}), {p + 4, 5}), 0xCBF43926U);
}

TEST(PublishWire, LabelsDatagramGoldenBytes) {
  std::vector<std::uint8_t> out(64);
  const std::uint8_t labels[] = {0x01, 0x02, 0x81, 0x42};
  const std::size_t n = encode_labels(out, 0x0102030405060708ULL, 42, 3, 4056, labels);
  ASSERT_EQ(n, 44U);
  EXPECT_EQ(hex({out.data(), n}),
            "50 53 47 55 01 01 20 00 "   // 'PSGU', version 1, LABELS, header 32
            "08 07 06 05 04 03 02 01 "   // writer epoch
            "2a 00 00 00 00 00 00 00 "   // frame 42
            "03 00 00 00 0c 00 00 00 "   // datagram 3, payload 12 bytes, reserved
            "d8 0f 00 00 04 00 00 00 "   // first point 4056, 4 labels
            "01 02 81 42");
  Datagram d;
  ASSERT_EQ(decode_datagram({out.data(), n}, d), DatagramStatus::kOk);
  EXPECT_EQ(d.header.type, PITSEG_UDP_LABELS);
  EXPECT_EQ(d.header.frame_sequence, 42U);
  EXPECT_EQ(d.labels_prefix.first_point, 4056U);
  ASSERT_EQ(d.labels.size(), 4U);
  EXPECT_EQ(d.labels[2], 0x81);
}

TEST(PublishWire, FrameEndGoldenBytes) {
  pitseg_udp_frame_end e{};
  e.total_points = 78750;
  e.label_datagrams = 59;
  e.labels_crc32 = 0xDEADBEEF;
  e.flags = PITSEG_FLAG_NO_RTK | PITSEG_FLAG_FALLBACK;
  e.stamp_utc_us = 1'715'652'000'000'000;
  e.valid_points = 70000;
  e.fallback_reason = 3;
  e.registration_status = 1;
  e.nav_fix = 2;
  e.position[0] = 1.5F;
  e.yaw_deg = -90.0F;
  e.publish_index = 7;
  std::vector<std::uint8_t> out(200);
  const std::size_t n = encode_frame_end(out, 5, 9, e);
  ASSERT_EQ(n, 128U);
  EXPECT_EQ(hex({out.data(), 32}),
            "50 53 47 55 01 02 20 00 05 00 00 00 00 00 00 00 09 00 00 00 00 00 00 00 3b 00 00 00 60 00 00 00");
  const std::uint8_t* p = out.data() + 32;
  EXPECT_EQ(hex({p, 24}), "9e 33 01 00 3b 00 00 00 ef be ad de 22 00 00 00 00 a8 04 5c 60 18 06 00");
  EXPECT_EQ(hex({p + 40, 4}), "70 11 01 00");   // valid points 70000
  EXPECT_EQ(hex({p + 64, 4}), "03 01 00 02");   // fallback reason, registration, pose status, fix
  EXPECT_EQ(hex({p + 72, 4}), "00 00 c0 3f");   // x 1.5f
  EXPECT_EQ(hex({p + 84, 4}), "00 00 b4 c2");   // yaw -90f
  EXPECT_EQ(hex({p + 88, 8}), "07 00 00 00 00 00 00 00");
  Datagram d;
  ASSERT_EQ(decode_datagram({out.data(), n}, d), DatagramStatus::kOk);
  EXPECT_EQ(d.end.total_points, 78750U);
  EXPECT_EQ(d.end.flags, PITSEG_FLAG_NO_RTK | PITSEG_FLAG_FALLBACK);
}

TEST(PublishWire, StatusDatagram) {
  pitseg_status s{};
  s.frames_published = 1234;
  s.flags = PITSEG_FLAG_SENSOR_SILENT;
  s.latency_p99_ms = 6.5F;
  std::vector<std::uint8_t> out(400);
  const std::size_t n = encode_status(out, 1, 1234, s);
  ASSERT_EQ(n, 288U);
  EXPECT_LT(n, PITSEG_UDP_MAX_DATAGRAM);
  EXPECT_EQ(out[5], PITSEG_UDP_STATUS);
  EXPECT_EQ(hex({out.data() + 32 + 32, 8}), "d2 04 00 00 00 00 00 00");  // frames_published at 32
  EXPECT_EQ(hex({out.data() + 32 + 16, 4}), "10 00 00 00");              // flags at 16
  Datagram d;
  ASSERT_EQ(decode_datagram({out.data(), n}, d), DatagramStatus::kOk);
  EXPECT_FLOAT_EQ(d.status.latency_p99_ms, 6.5F);
}

TEST(PublishWire, DecoderRejectsEveryMalformation) {
  std::vector<std::uint8_t> good(64);
  const std::uint8_t labels[] = {1, 2, 3};
  const std::size_t n = encode_labels(good, 1, 1, 0, 0, labels);
  Datagram d;
  EXPECT_EQ(decode_datagram({good.data(), 10}, d), DatagramStatus::kTooShort);
  EXPECT_EQ(decode_datagram({good.data(), n - 1}, d), DatagramStatus::kTooShort);
  auto bad = good;
  bad[0] ^= 1;
  EXPECT_EQ(decode_datagram({bad.data(), n}, d), DatagramStatus::kBadMagic);
  bad = good;
  bad[4] = 2;
  EXPECT_EQ(decode_datagram({bad.data(), n}, d), DatagramStatus::kBadVersion);
  bad = good;
  bad[5] = 9;
  EXPECT_EQ(decode_datagram({bad.data(), n}, d), DatagramStatus::kBadType);
  bad = good;
  bad[36] = 7;  // point_count 7 but 3 labels follow
  EXPECT_EQ(decode_datagram({bad.data(), n}, d), DatagramStatus::kBadPayload);
  bad = good;
  bad[5] = PITSEG_UDP_FRAME_END;  // FRAME_END with an 11-byte payload
  EXPECT_EQ(decode_datagram({bad.data(), n}, d), DatagramStatus::kBadPayload);
}

TEST(PublishWire, LabelsPerDatagramKeepsUnder1400) {
  EXPECT_EQ(labels_per_datagram(PITSEG_UDP_DEFAULT_DATAGRAM), 1352U);
  EXPECT_LT(PITSEG_UDP_DEFAULT_DATAGRAM, 1400U);
}

// The header as documented, read as raw bytes from /dev/shm like a reader in another language.
TEST(PublishWire, SharedMemoryHeaderGoldenLayout) {
  const std::string name = "/pitseg_wire_test_" + std::to_string(getpid());
  {
    ShmWriter w({name, 3, 1000, 0600});
    const int fd = shm_open(name.c_str(), O_RDONLY, 0);
    ASSERT_GE(fd, 0);
    std::vector<std::uint8_t> h(4096);
    ASSERT_EQ(pread(fd, h.data(), h.size(), 0), 4096);
    close(fd);
    auto u32 = [&](std::size_t o) { std::uint32_t v; std::memcpy(&v, &h[o], 4); return v; };
    auto u64 = [&](std::size_t o) { std::uint64_t v; std::memcpy(&v, &h[o], 8); return v; };
    EXPECT_EQ(hex({h.data(), 8}), "50 53 47 4d 01 00 00 00");  // 'PSGM', version 1
    EXPECT_EQ(u32(8), 4096U);   // header size
    EXPECT_EQ(u32(12), 3U);     // slots
    EXPECT_EQ(u32(16), 1000U);  // max points
    EXPECT_EQ(u32(20), 512U);   // meta size
    // Arrays after the 512-byte meta, each 64-byte aligned: labels 1000 B, x/y/z 4000 B each,
    // intensity 1000 B, time 4000 B; the slot rounded up to a page.
    EXPECT_EQ(u32(40), 512U);
    EXPECT_EQ(u32(44), 1536U);
    EXPECT_EQ(u32(48), 5568U);
    EXPECT_EQ(u32(52), 9600U);
    EXPECT_EQ(u32(56), 13632U);
    EXPECT_EQ(u32(60), 14656U);
    EXPECT_EQ(u64(24), 20480U);                      // slot stride
    EXPECT_EQ(u64(32), 4096U + 3U * 20480U);         // total size
    EXPECT_EQ(u64(32), shm_segment_size(3, 1000));
    EXPECT_EQ(u64(64), w.epoch());
    EXPECT_EQ(u64(72), static_cast<std::uint64_t>(getpid()));
    EXPECT_EQ(u32(88), PITSEG_WRITER_RUNNING);
    EXPECT_EQ(u32(92), PITSEG_SHM_NO_SLOT);
    EXPECT_EQ(u64(96), 0U);
  }
  shm_unlink(name.c_str());
}

}  // namespace
}  // namespace pitseg::drivers::publish
