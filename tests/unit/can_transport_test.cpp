// candump lines and files, cannelloni datagrams (the spec's worked example), SocketCAN errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/can/cannelloni.hpp"
#include "pitseg/drivers/can/socketcan.hpp"
#include "pitseg/drivers/cgi610/can_decoder.hpp"
#include "pitseg/drivers/cgi610/can_encoder.hpp"
#include "pitseg/drivers/cgi610/gpchc.hpp"
#include "support/cgi610_vectors.hpp"

namespace pitseg::drivers::can {
namespace {

namespace fs = std::filesystem;

// test vectors §6.2 as candump lines (Intel).
constexpr std::array<const char*, 8> kSpecLog{
    "(1716022857.450000) vcan0 320#0A093AB1D5200000",
    "(1716022857.450200) vcan0 321#4300B0FFFF0A0000",
    "(1716022857.450400) vcan0 322#A9FFAF1700FC2600",
    "(1716022857.450600) vcan0 323#0219011800001E1C",
    "(1716022857.450800) vcan0 325#06F1030000000000",
    "(1716022857.451000) vcan0 32A#91414D002B000000",
    "(1716022857.451200) vcan0 32D#8D471C7B02000000",
    "(1716022857.451400) vcan0 32E#1D084EB100000000",
};

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("pitseg_test_" + std::to_string(::getpid()) + "_" + name);
}

TEST(Candump, ParsesTheGrammar) {
  CanFrame f;
  ASSERT_EQ(parse_candump_line("(1789462171.002222) can7 320#8409DCC7310C0000", f), CandumpLine::kFrame);
  EXPECT_EQ(f.id, 0x320U);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[0], 0x84);
  EXPECT_EQ(f.data[7], 0x00);
  EXPECT_EQ(f.stamp_ns, 1'789'462'171'002'222'000);
  EXPECT_EQ(f.interface_name(), "can7");

  ASSERT_EQ(parse_candump_line("(1716022857.450200) can0 18FEF100#0011", f), CandumpLine::kFrame);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x18FEF100U);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(f.can_id(), 0x98FEF100U);

  ASSERT_EQ(parse_candump_line("(1716022857.450400) can0 123#R", f), CandumpLine::kFrame);
  EXPECT_TRUE(f.rtr);
  EXPECT_EQ(f.len, 0);
  ASSERT_EQ(parse_candump_line("(1716022857.450400) can0 123#R4", f), CandumpLine::kFrame);
  EXPECT_TRUE(f.rtr);
  EXPECT_EQ(f.len, 4);
  EXPECT_TRUE(f.payload().empty());

  ASSERT_EQ(parse_candump_line("(1716022857.450600) can0 123##1112233", f), CandumpLine::kFrame);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.fd_flags, kFdBrs);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[2], 0x33);

  // Direction token and other trailing tokens are ignored; lowercase and '.' separators accepted.
  ASSERT_EQ(parse_candump_line("(1716022857.450800) vcan0 32A#91414D002B000000 R", f), CandumpLine::kFrame);
  EXPECT_EQ(f.id, 0x32AU);
  ASSERT_EQ(parse_candump_line("(1716022857.450800) vcan0 32a#91.41.4d.00 T extra\r\n", f), CandumpLine::kFrame);
  EXPECT_EQ(f.len, 4);
  EXPECT_EQ(f.data[2], 0x4D);

  // Nanosecond stamps (-N) and relative stamps (-t z).
  ASSERT_EQ(parse_candump_line("(1716022857.450800123) can0 100#", f), CandumpLine::kFrame);
  EXPECT_EQ(f.stamp_ns, 1'716'022'857'450'800'123);
  EXPECT_EQ(f.len, 0);
  ASSERT_EQ(parse_candump_line("(000.123456) can0 100#01", f), CandumpLine::kFrame);
  EXPECT_EQ(f.stamp_ns, 123'456'000);

  // Error frames, raw DLC suffix, interface names right-aligned with padding.
  ASSERT_EQ(parse_candump_line("(1.000000) can0 20000004#0004000000000000", f), CandumpLine::kFrame);
  EXPECT_TRUE(f.error);
  EXPECT_EQ(f.id, 4U);
  ASSERT_EQ(parse_candump_line("(1.000000) can0 123#1122334455667788_C", f), CandumpLine::kFrame);
  EXPECT_EQ(f.len, 8);
  ASSERT_EQ(parse_candump_line("(1.000000)  can0 123#11", f), CandumpLine::kFrame);
  EXPECT_EQ(f.interface_name(), "can0");
}

TEST(Candump, RejectsWhatIsNotTheGrammar) {
  CanFrame f;
  EXPECT_EQ(parse_candump_line("", f), CandumpLine::kEmpty);
  EXPECT_EQ(parse_candump_line("   \r\n", f), CandumpLine::kEmpty);
  EXPECT_EQ(parse_candump_line("DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)", f),
            CandumpLine::kComment);
  EXPECT_EQ(parse_candump_line("# a comment", f), CandumpLine::kComment);
  EXPECT_EQ(parse_candump_line("(1716022857.4502) can0 123#11", f), CandumpLine::kMalformed);  // 4 digits
  EXPECT_EQ(parse_candump_line("(1716022857.4502000) can0 123#11", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857) can0 123#11", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200 can0 123#11", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 12#11", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 800#11", f), CandumpLine::kMalformed);  // > 0x7FF
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 123#1", f), CandumpLine::kMalformed);   // odd digits
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 123#112233445566778899", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 123#11_C", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 123#GG", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 123#R9", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 123##", f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1716022857.450200) can0 C0123#81:00:00000000#11", f),
            CandumpLine::kUnsupported);  // CAN XL
  EXPECT_EQ(parse_candump_line("(1716022857.450200) averyveryverylongifname 123#11", f),
            CandumpLine::kMalformed);
  std::string fd64 = "(1.000000) can0 123##0" + std::string(128, 'A');
  EXPECT_EQ(parse_candump_line(fd64, f), CandumpLine::kFrame);
  EXPECT_EQ(f.len, 64);
  EXPECT_EQ(parse_candump_line(fd64 + "AA", f), CandumpLine::kMalformed);
  // Found by fuzz_can: seconds whose nanoseconds overflow int64 wrapped to a negative stamp, and
  // a NUL in the interface name made the name vanish.
  EXPECT_EQ(parse_candump_line("(9716022857.450600) can0 323#11", f), CandumpLine::kMalformed);
  ASSERT_EQ(parse_candump_line("(9223372035.999999) can0 323#11", f), CandumpLine::kFrame);
  EXPECT_EQ(f.stamp_ns, 9'223'372'035'999'999'000);
  using std::string_view_literals::operator""sv;
  EXPECT_EQ(parse_candump_line("(1.400000) c\0n0 323#11"sv, f), CandumpLine::kMalformed);
  EXPECT_EQ(parse_candump_line("(1.400000) can\x01 323#11", f), CandumpLine::kMalformed);
}

TEST(Candump, FormatterRoundTripsAndMatchesTheSpecLines) {
  for (const char* line : kSpecLog) {
    CanFrame f;
    ASSERT_EQ(parse_candump_line(line, f), CandumpLine::kFrame);
    EXPECT_EQ(format_candump_line(f), line);
  }
  CanFrame f;
  f.id = 0x18FEF100;
  f.extended = true;
  f.len = 2;
  f.data[1] = 0x11;
  f.stamp_ns = 5'000'001'000;
  EXPECT_EQ(format_candump_line(f, "can1"), "(0000000005.000001) can1 18FEF100#0011");
  EXPECT_EQ(format_candump_line(f, "can1", true), "(0000000005.000001000) can1 18FEF100#0011");
  f.fd = true;
  f.fd_flags = kFdBrs;
  f.extended = false;
  f.id = 0x123;
  EXPECT_EQ(format_candump_line(f), "(0000000005.000001) can0 123##10011");
  f.fd = false;
  f.rtr = true;
  EXPECT_EQ(format_candump_line(f), "(0000000005.000001) can0 123#R2");
  f.rtr = false;
  f.error = true;
  f.id = 4;
  EXPECT_EQ(format_candump_line(f), "(0000000005.000001) can0 20000004#0011");
  for (const std::string& l : {format_candump_line(f), std::string("(1.000000) can0 123#R2"),
                               std::string("(1.000000) can0 123##30011")}) {
    CanFrame a, b;
    ASSERT_EQ(parse_candump_line(l, a), CandumpLine::kFrame) << l;
    ASSERT_EQ(parse_candump_line(format_candump_line(a), b), CandumpLine::kFrame) << l;
    EXPECT_TRUE(same_frame(a, b)) << l;
  }
}

TEST(Candump, FileSourceFeedsTheDecoderAndMapsInterfaces) {
  const fs::path path = temp_path("spec.log");
  {
    std::ofstream out(path);
    out << "# recorded on the bench\n";
    for (const char* l : kSpecLog) out << l << "\n";
    out << "(1716022857.451600) can1 320#0A093AB1D5200000\n";  // another bus
    out << "DROPCOUNT: dropped 1 CAN frames\n\n(garbage\n";
  }
  CandumpSourceConfig c;
  c.path = path.string();
  c.interface_map = {parse_interface_assignment("can0=vcan0")};
  ASSERT_EQ(c.interface_map[0].first, "vcan0");
  ASSERT_EQ(c.interface_map[0].second, "can0");
  CandumpFileSource src(c);
  cgi610::CanEpochAssembler a;
  CanFrame f;
  cgi610::NavSample n;
  int frames = 0;
  while (src.next(f, std::chrono::milliseconds(0)) == ReadStatus::kOk) {
    EXPECT_EQ(f.interface_name(), "can0");
    ++frames;
    a.add(f, n);
  }
  EXPECT_EQ(frames, 8);
  ASSERT_TRUE(a.flush(n));
  EXPECT_TRUE(n.usable());
  EXPECT_EQ(n.gps_week, 2314);
  EXPECT_NEAR(n.latitude_deg, 29.74681117, 1e-12);
  EXPECT_NEAR(n.heading_deg, 167.85, 1e-9);
  EXPECT_EQ(n.arrival_ns, 1'716'022'857'451'400'000);  // the last frame's log stamp
  const CanSourceStats& s = src.stats();
  EXPECT_EQ(s.lines, 13U);
  EXPECT_EQ(s.comments, 2U);
  EXPECT_EQ(s.empty_lines, 1U);
  EXPECT_EQ(s.malformed, 1U);
  EXPECT_EQ(s.filtered, 1U);
  EXPECT_EQ(s.frames, 8U);
  fs::remove(path);
  EXPECT_THROW(CandumpFileSource({path.string(), 0.0, {}}), std::runtime_error);
  EXPECT_TRUE(parse_interface_assignment("nonsense").first.empty());
}

TEST(Candump, PacedReplayTakesAboutTheLogTime) {
  const fs::path path = temp_path("paced.log");
  {
    std::ofstream out(path);
    out << "(100.000000) can0 100#01\n(100.050000) can0 100#02\n(100.100000) can0 100#03\n";
  }
  CandumpFileSource src({path.string(), 2.0, {}});  // twice as fast: 50 ms
  CanFrame f;
  const auto t0 = std::chrono::steady_clock::now();
  int n = 0;
  while (src.next(f, std::chrono::milliseconds(0)) == ReadStatus::kOk) ++n;
  const auto dt = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(n, 3);
  EXPECT_GE(dt, std::chrono::milliseconds(45));  // a lower bound only
  fs::remove(path);
}

// spec can-bench §3.1 worked example.
const std::vector<std::uint8_t> kWorked = test::hex_bytes(
    "02 00 05 00 02 | 00 00 03 20 08 84 09 DC C7 31 0C 00 00 | 00 00 03 2A 06 91 41 4D 00 2B 00");

TEST(Cannelloni, WorkedDatagramDecodes) {
  ASSERT_EQ(kWorked.size(), 29U);
  std::array<CanFrame, 4> out{};
  const CannelloniDecoded d = decode_cannelloni(kWorked, out);
  ASSERT_EQ(d.status, CannelloniStatus::kOk);
  EXPECT_EQ(d.header.seq_no, 5);
  EXPECT_EQ(d.header.count, 2);
  ASSERT_EQ(d.frames, 2U);
  EXPECT_EQ(out[0].id, 0x320U);
  EXPECT_EQ(out[0].len, 8);
  EXPECT_EQ(test::hex_string(out[0].data.data(), 8), "8409DCC7310C0000");
  EXPECT_EQ(out[1].id, 0x32AU);
  EXPECT_EQ(out[1].len, 6);
  EXPECT_EQ(test::hex_string(out[1].data.data(), 6), "91414D002B00");
  cgi610::NavSample t;
  ASSERT_TRUE(cgi610::decode_can_message(cgi610::CanMessage::kTime, out[0].payload(), {}, t));
  EXPECT_EQ(t.gps_week, 2436);
}

TEST(Cannelloni, EncoderWritesTheWorkedDatagramByteForByte) {
  std::array<CanFrame, 2> frames{CanFrame::data_frame(0x320, test::hex_bytes("8409DCC7310C0000")),
                                 CanFrame::data_frame(0x32A, test::hex_bytes("91414D002B00"))};
  std::array<std::uint8_t, 64> buf{};
  std::size_t written = 0;
  const std::size_t n = encode_cannelloni(5, frames, buf, written);
  EXPECT_EQ(written, 2U);
  ASSERT_EQ(n, kWorked.size());
  EXPECT_TRUE(std::equal(kWorked.begin(), kWorked.end(), buf.begin()));
  // Extended id, RTR (len but no bytes) and FD (flags byte) round-trip.
  CanFrame ext = CanFrame::data_frame(0, test::hex_bytes("0011"));
  ext.id = 0x18FEF100;
  ext.extended = true;
  CanFrame rtr;
  rtr.id = 0x123;
  rtr.rtr = true;
  rtr.len = 4;
  CanFrame fd;
  fd.id = 0x124;
  fd.fd = true;
  fd.fd_flags = kFdBrs | kFdEsi;
  fd.len = 12;
  fd.data[11] = 0xEE;
  const std::array<CanFrame, 3> more{ext, rtr, fd};
  const std::size_t m = encode_cannelloni(255, more, buf, written);
  EXPECT_EQ(written, 3U);
  EXPECT_EQ(test::hex_string(buf.data() + 5, 7), "98FEF100020011");  // spec example
  EXPECT_EQ(m, 5U + 7U + 5U + (5U + 1U + 12U));
  std::array<CanFrame, 3> back{};
  const CannelloniDecoded d = decode_cannelloni({buf.data(), m}, back);
  ASSERT_EQ(d.status, CannelloniStatus::kOk);
  ASSERT_EQ(d.frames, 3U);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(same_frame(back[i], more[i])) << i;
  EXPECT_EQ(back[1].len, 4);
  EXPECT_EQ(back[2].fd_flags, kFdBrs | kFdEsi);
  // Frames that do not fit are left for the next datagram.
  std::array<std::uint8_t, 20> small{};
  EXPECT_EQ(encode_cannelloni(0, frames, small, written), 18U);
  EXPECT_EQ(written, 1U);
}

TEST(Cannelloni, GarbageAndTruncationAreCounted) {
  std::array<CanFrame, 4> out{};
  EXPECT_EQ(decode_cannelloni({kWorked.data(), 4}, out).status, CannelloniStatus::kTooShort);
  auto v = kWorked;
  v[0] = 1;
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kBadVersion);
  v = kWorked;
  v[1] = 1;  // ACK
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kNotData);
  v = kWorked;
  v[3] = v[4] = 0;
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kEmpty);
  for (std::size_t len = 5; len < kWorked.size(); ++len) {  // every cut
    const CannelloniDecoded d = decode_cannelloni({kWorked.data(), len}, out);
    EXPECT_EQ(d.status, CannelloniStatus::kTruncated) << len;
    EXPECT_EQ(d.frames, len >= 5 + 13 ? 1U : 0U) << len;
  }
  v = kWorked;
  v[9] = 0x80 | 65;  // FD length 65: CVE-2026-37539
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kBadLength);
  v[9] = 9;  // classic length 9
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kBadLength);
  v = kWorked;
  v.push_back(0);
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kCountMismatch);
  v = kWorked;
  v[4] = 3;  // says 3 frames, has 2
  EXPECT_EQ(decode_cannelloni(v, out).status, CannelloniStatus::kTruncated);
  EXPECT_EQ(decode_cannelloni(kWorked, std::span<CanFrame>(out.data(), 1)).status,
            CannelloniStatus::kOutputFull);
  std::mt19937 rng(3);
  for (int i = 0; i < 20000; ++i) {
    std::vector<std::uint8_t> g(rng() % 100);
    for (auto& b : g) b = static_cast<std::uint8_t>(rng());
    if (!g.empty()) g[0] = 2;
    if (g.size() > 1) g[1] = 0;
    const CannelloniDecoded d = decode_cannelloni(g, out);
    EXPECT_LE(d.frames, out.size());
  }
}

TEST(Candump, RandomLinesNeverCrashAndRandomFramesAreCounted) {
  std::mt19937 rng(11);
  const std::string alphabet = "0123456789ABCDEFabcdef#R._() \tcanv";
  std::size_t frames = 0, malformed = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string line = i % 2 == 0 ? "(1716022857.450000) can0 " : "(";
    const std::size_t n = rng() % 40;
    for (std::size_t k = 0; k < n; ++k) line += alphabet[rng() % alphabet.size()];
    CanFrame f;
    const CandumpLine r = parse_candump_line(line, f);
    if (r == CandumpLine::kFrame) {
      ++frames;
      EXPECT_LE(f.len, f.fd ? kMaxFdLen : kMaxClassicLen);
    }
    if (r == CandumpLine::kMalformed) ++malformed;
  }
  EXPECT_GT(frames, 0U);
  EXPECT_GT(malformed, 10000U);
  // Random frames on the CGI-610 ids: everything is counted, implausible epochs are flagged.
  cgi610::CanEpochAssembler a;
  cgi610::NavSample out;
  std::size_t published = 0, usable = 0;
  for (int i = 0; i < 50000; ++i) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(0x31E + rng() % 20);
    f.len = static_cast<std::uint8_t>(rng() % 9);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    if (a.add(f, out)) {
      ++published;
      if (out.usable()) ++usable;
    }
  }
  const auto& st = a.stats();
  EXPECT_EQ(st.frames, 50000U);
  EXPECT_EQ(st.used + st.other_id + st.short_frame + st.no_epoch + st.duplicate + st.repeated_time, 50000U);
  EXPECT_EQ(st.published, published);
  EXPECT_GT(st.implausible, 0U);
  EXPECT_LT(usable, published / 10 + 1);
}

TEST(SocketCan, ClearErrorsWithoutCanSupport) {
  try {
    SocketCanSource s({"nosuchcan0"});
    FAIL() << "opened a missing interface";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "no such CAN interface 'nosuchcan0'");
  }
  // "lo" exists but is no CAN interface; without kernel CAN support the socket fails first.
  try {
    SocketCanSource s({"lo"});
    FAIL() << "opened lo as CAN";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (can_supported()) {
      EXPECT_EQ(what, "'lo' is not a CAN interface");
    } else {
      EXPECT_EQ(what.rfind("CAN not supported by this kernel", 0), 0U) << what;
    }
  }
  EXPECT_THROW(SocketCanSource({""}), std::runtime_error);
}

}  // namespace
}  // namespace pitseg::drivers::can
