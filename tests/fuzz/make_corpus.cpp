// Writes the seed corpora of the fuzz targets (tests/fuzz/corpus/<target>/) from the tests' data
// and the spec vectors, in each target's input layout. Run it again after changing a layout:
//   build/tests/fuzz/pitseg_fuzz_make_corpus tests/fuzz/corpus
// Seeds are kept to a few KB per target.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "pitseg/config/map_files.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/core/map/tile.hpp"
#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/can/cannelloni.hpp"
#include "pitseg/drivers/cgi610/binary.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/net/pcap_writer.hpp"
#include "pitseg/drivers/rsm1/encoder.hpp"
#include "support/cgi610_vectors.hpp"
#include "support/frame_sink.hpp"
#include "support/synthetic_world.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers;
namespace fs = std::filesystem;

using Bytes = std::vector<std::uint8_t>;

fs::path g_root;

void write(const std::string& target, const std::string& name, const Bytes& b) {
  const fs::path dir = g_root / target;
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!out) throw std::runtime_error("cannot write " + (dir / name).string());
  std::printf("%s/%s: %zu bytes\n", target.c_str(), name.c_str(), b.size());
}

Bytes text(const std::string& s) { return {s.begin(), s.end()}; }

void u8(Bytes& b, unsigned v) { b.push_back(static_cast<std::uint8_t>(v)); }
void u16(Bytes& b, std::size_t v) {
  u8(b, v & 0xFFU);
  u8(b, (v >> 8) & 0xFFU);
}
void u32(Bytes& b, std::uint32_t v) {
  u16(b, v & 0xFFFFU);
  u16(b, v >> 16);
}
void record(Bytes& b, unsigned kind, std::span<const std::uint8_t> payload) {
  u8(b, kind);
  u16(b, payload.size());
  b.insert(b.end(), payload.begin(), payload.end());
}
void record(Bytes& b, unsigned kind, const std::string& s) {
  record(b, kind, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
}

Bytes read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("pitseg_corpus_" + std::to_string(::getpid()) + "_" + name);
}

// The first datagrams of the synthetic capture (an MSOP, and the DIFOP if it has one).
std::vector<Bytes> capture_datagrams(std::size_t max_msop) {
  net::PcapSourceConfig c;
  c.path = std::string(PITSEG_TEST_DATA_DIR) + "/rs-m1/synthetic_m1_2frames.pcap";
  net::PcapSource src(c);
  std::vector<Bytes> out;
  net::Datagram d;
  std::size_t msop = 0;
  bool difop = false;
  while (src.next(d, std::chrono::milliseconds(0)) == net::ReadStatus::kOk) {
    if (d.dst_port == rsm1::kDefaultMsopPort && msop < max_msop) {
      out.emplace_back(d.payload.begin(), d.payload.end());
      ++msop;
    } else if (d.dst_port == rsm1::kDefaultDifopPort && !difop) {
      out.emplace_back(d.payload.begin(), d.payload.end());
      difop = true;
    }
    if (msop == max_msop && difop) break;
  }
  return out;
}

void rsm1_seeds() {
  // Compact packets (header + first two blocks; the rest zero): a frame that opens, loses a
  // packet, reorders, duplicates, and closes on its last psn.
  auto compact = [](std::uint16_t psn, std::int64_t t, std::uint8_t wave = 0x04) {
    const auto p = test::make_packet(psn, t, wave);
    return Bytes(p.begin() + 4, p.begin() + 4 + 28 + 2 * 47);
  };
  Bytes s{0x28};  // layout none, reorder window 10
  for (int psn : {1, 2, 4, 3, 3, 5, 630}) {
    record(s, 0x80 | (1U << 2), compact(static_cast<std::uint16_t>(psn), test::packet_time_us(0, psn)));
  }
  record(s, 0x80 | (1U << 2), compact(1, test::packet_time_us(1, 1)));
  write("rsm1", "compact_frame", s);

  Bytes dual{0x29};
  for (int psn : {1, 2, 1260}) {
    record(dual, 0x80, compact(static_cast<std::uint16_t>(psn), test::packet_time_us(0, psn), 0x00));
  }
  record(dual, 0x80, compact(3, test::packet_time_us(0, 3)));  // mode change
  write("rsm1", "compact_dual_mode_change", dual);

  // Real datagrams from the synthetic capture, and a DIFOP under each layout.
  const auto d = capture_datagrams(1);
  for (std::size_t i = 0; i < d.size(); ++i) {
    Bytes r{static_cast<std::uint8_t>(i)};  // layouts none / A
    record(r, d[i].size() == rsm1::kDifopLen ? 1U : 0U, d[i]);
    write("rsm1", "capture_" + std::to_string(i), r);
  }
  rsm1::DifopInfo info;
  info.frame_rate = 10;
  info.sensor_ip = {192, 168, 1, 200};
  info.host_ip = {192, 168, 1, 102};
  info.msop_port = 6699;
  info.difop_port = 7788;
  const auto difop = rsm1::make_difop(info);
  for (unsigned layout = 1; layout < 4; ++layout) {
    Bytes r{static_cast<std::uint8_t>(layout)};
    record(r, 0x40 | 1U, std::span<const std::uint8_t>(difop).subspan(8));
    write("rsm1", "difop_layout_" + std::to_string(layout), r);
  }
}

// Ethernet + IPv4 + UDP by hand, with a fragment offset / MF flag.
Bytes ipv4(std::uint16_t id, std::uint32_t offset, bool mf, std::span<const std::uint8_t> payload,
           std::uint8_t proto = 17) {
  Bytes f(14, 0);
  f[12] = 0x08;
  Bytes ip(20, 0);
  ip[0] = 0x45;
  const std::size_t total = 20 + payload.size();
  ip[2] = static_cast<std::uint8_t>(total >> 8);
  ip[3] = static_cast<std::uint8_t>(total);
  ip[4] = static_cast<std::uint8_t>(id >> 8);
  ip[5] = static_cast<std::uint8_t>(id);
  const std::uint32_t ff = (mf ? 0x2000U : 0U) | (offset / 8);
  ip[6] = static_cast<std::uint8_t>(ff >> 8);
  ip[7] = static_cast<std::uint8_t>(ff);
  ip[8] = 64;
  ip[9] = proto;
  const std::uint8_t src[4] = {192, 168, 1, 200}, dst[4] = {192, 168, 1, 102};
  std::copy(src, src + 4, ip.begin() + 12);
  std::copy(dst, dst + 4, ip.begin() + 16);
  f.insert(f.end(), ip.begin(), ip.end());
  f.insert(f.end(), payload.begin(), payload.end());
  return f;
}

Bytes udp(std::uint16_t dst_port, std::size_t payload_len) {
  Bytes u(8, 0);
  u[0] = 0x1A;
  u[1] = 0x2B;
  u[2] = static_cast<std::uint8_t>(dst_port >> 8);
  u[3] = static_cast<std::uint8_t>(dst_port);
  const std::size_t len = 8 + payload_len;
  u[4] = static_cast<std::uint8_t>(len >> 8);
  u[5] = static_cast<std::uint8_t>(len);
  for (std::size_t i = 0; i < payload_len; ++i) u.push_back(static_cast<std::uint8_t>(i));
  return u;
}

void net_seeds() {
  const Bytes dgram = udp(6699, 40);
  Bytes s{0};  // Ethernet
  record(s, 0, ipv4(1, 0, false, dgram));
  // The same datagram in three fragments, the middle one late.
  const Bytes big = udp(7788, 120);
  const std::span<const std::uint8_t> b(big);
  record(s, 1, ipv4(2, 0, true, b.subspan(0, 48)));
  record(s, 1, ipv4(2, 96, false, b.subspan(96)));
  record(s, 1, ipv4(2, 48, true, b.subspan(48, 48)));
  record(s, 1, ipv4(3, 0, false, dgram, 6));  // TCP
  write("net", "ethernet_fragments", s);

  // VLAN-tagged, and the same IPv4 packet as raw IP (link byte 5 = DLT_RAW).
  Bytes vlan{0};
  Bytes tagged = ipv4(4, 0, false, dgram);
  const std::uint8_t tag[4] = {0x81, 0x00, 0x00, 0x05};
  tagged.insert(tagged.begin() + 12, tag, tag + 4);
  record(vlan, 0, tagged);
  write("net", "vlan", vlan);
  Bytes raw{5};
  const Bytes eth = ipv4(5, 0, false, dgram);
  record(raw, 0, std::span<const std::uint8_t>(eth).subspan(14));
  write("net", "raw_ip", raw);
}

void pcap_seeds() {
  struct Case {
    std::string name;
    net::PcapWriterConfig config;
  };
  std::vector<Case> cases(4);
  cases[0].name = "ethernet_ns";
  cases[1].name = "sll_us";
  cases[1].config.link_type = 113;
  cases[1].config.nanosecond = false;
  cases[2].name = "vlan_fragments";
  cases[2].config.vlan_id = 7;
  cases[2].config.mtu = 576;
  cases[3].name = "sll2_raw";
  cases[3].config.link_type = 276;
  const auto p1 = test::make_packet(1, test::packet_time_us(0, 1));
  for (auto& c : cases) {
    const fs::path path = temp_file(c.name + ".pcap");
    c.config.path = path.string();
    {
      net::PcapWriter w(c.config);
      const std::int64_t t = test::packet_time_us(0, 1) * 1000;
      if (c.name == "vlan_fragments") {
        w.write_udp(0xC0A801C8, 6699, 0xC0A80166, 6699, p1, t);
      } else {
        const Bytes small(p1.begin(), p1.begin() + 64);
        w.write_udp(0xC0A801C8, 6699, 0xC0A80166, 6699, small, t);
        w.write_udp(0xC0A801C8, 7788, 0xC0A80166, 5555, small, t + 1000);
        const std::uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
        w.write_raw(junk, t + 2000, 60);
      }
    }
    Bytes b = read_file(path);
    fs::remove(path);
    write("pcap", c.name, b);
  }
}

void serial_seeds() {
  const auto lines1 = test::read_lines(test::kLog1);
  const auto lines2 = test::read_lines(test::kLog2);
  Bytes raw{18 | 0x20};
  for (std::size_t i = 0; i < 3 && i < lines1.size(); ++i) record(raw, 0, lines1[i] + "\r\n");
  for (std::size_t i = 0; i < 2 && i < lines2.size(); ++i) record(raw, 3, lines2[i] + "\r\n");
  write("cgi610_serial", "captures", raw);

  // Sentence bodies: the parser's input gets `$`, `*hh` and CR LF added by the harness.
  auto body = [](const std::string& s) {
    return s.substr(1, s.rfind('*') - 1);
  };
  Bytes sentences{18};
  for (std::size_t i = 0; i < 3; ++i) record(sentences, 1 | (20U << 2), body(test::kGpchcVectors[i]));
  record(sentences, 1, body(test::kGpchcxVector));
  record(sentences, 1, body(test::kGgaVector));
  record(sentences, 1, std::string("GPRMC,072632.30,A,3100.0000000,N,12100.0000000,E,0.0,0.0,180524,,,A"));
  write("cgi610_serial", "sentences", sentences);

  // The spec's binary frame: as it is, and as header + payload for the harness to close.
  const Bytes frame = test::hex_bytes(test::kInspvatzcbHex);
  Bytes bin{18 | 0x20};
  record(bin, 0 | (60U << 2), frame);
  record(bin, 2, std::span<const std::uint8_t>(frame).subspan(4, frame.size() - 8));
  record(bin, 0, body(test::kGpchcVectors[3]) + "\r\n");  // text after a frame
  write("cgi610_serial", "binary", bin);
}

const std::vector<std::string> kSpecLog = {
    "(1716022857.450000) vcan0 320#0A093AB1D5200000", "(1716022857.450200) vcan0 321#4300B0FFFF0A0000",
    "(1716022857.450400) vcan0 322#A9FFAF1700FC2600", "(1716022857.450600) vcan0 323#0219011800001E1C",
    "(1716022857.450800) vcan0 325#06F1030000000000", "(1716022857.451000) vcan0 32A#91414D002B000000",
    "(1716022857.451200) vcan0 32D#8D471C7B02000000", "(1716022857.451400) vcan0 32E#1D084EB100000000",
};

std::vector<can::CanFrame> spec_frames() {
  std::vector<can::CanFrame> out;
  for (const auto& l : kSpecLog) {
    can::CanFrame f;
    if (can::parse_candump_line(l, f) == can::CandumpLine::kFrame) out.push_back(f);
  }
  return out;
}

void can_seeds() {
  Bytes lines{0};  // v2, Intel
  for (const auto& l : kSpecLog) record(lines, 0, l);
  // The next epoch's time frame closes the first; then an FD, an RTR and an error frame.
  record(lines, 0, std::string("(1716022857.500000) vcan0 320#0A093AE3D5200000"));
  record(lines, 0, std::string("(1716022857.500100) can0 18FEF100##1AABBCC"));
  record(lines, 0, std::string("(1716022857.500200) can0 123#R4"));
  record(lines, 0, std::string("(1716022857.500300) can0 20000004#0004000000000000"));
  write("can", "spec_log", lines);

  Bytes frames{2};  // v2, Motorola: the same bytes decode to implausible values
  for (const auto& f : spec_frames()) record(frames, 1U | ((f.id - 0x320U) << 4), f.payload());
  write("can", "spec_frames_motorola", frames);
  Bytes v1{1};
  for (const auto& f : spec_frames()) record(v1, 1U | ((f.id - 0x320U) << 4), f.payload());
  write("can", "spec_frames_v1", v1);
}

void cannelloni_seeds() {
  const auto frames = spec_frames();
  Bytes out(can::kCannelloniMaxDatagram);
  std::size_t written = 0;
  const std::size_t n = can::encode_cannelloni(7, frames, out, written);
  Bytes s{63};
  record(s, 0, std::span<const std::uint8_t>(out.data(), n));
  // An FD frame and an RTR frame in one datagram.
  std::vector<can::CanFrame> odd(2);
  odd[0].id = 0x18FEF100;
  odd[0].extended = true;
  odd[0].fd = true;
  odd[0].fd_flags = can::kFdBrs;
  odd[0].len = 12;
  odd[1].id = 0x123;
  odd[1].rtr = true;
  odd[1].len = 4;
  const std::size_t m = can::encode_cannelloni(8, odd, out, written);
  record(s, 0, std::span<const std::uint8_t>(out.data(), m));
  write("cannelloni", "spec_epoch", s);
  Bytes small{1};  // output room 2: kOutputFull
  record(small, 0, std::span<const std::uint8_t>(out.data(), m));
  const std::size_t k = can::encode_cannelloni(9, frames, out, written);
  record(small, 0, std::span<const std::uint8_t>(out.data(), k));
  write("cannelloni", "output_full", small);
}

void yaml_seeds() {
  write("rig_yaml", "rig.yaml", read_file(fs::path(PITSEG_SOURCE_DIR) / "config" / "rig.yaml"));
  write("rig_yaml", "formatted", text(config::format_rig(core::Rig{})));
  write("rig_yaml", "msl", text("nav:\n  altitude_datum: msl\n  geoid_separation_m: -31.5\n"
                                "lidar: {translation_m: [1, 2, 3], rotation_rpy_deg: [0, 90, 180]}\n"));

  const fs::path dir = temp_file("map");
  config::MapFolderInfo info;
  info.meta.origin = {-23.36, 119.73, 600.0};
  info.meta.cell_size = 0.5F;
  info.meta.tile_cells = 128;
  info.meta.tiles = {{0, 0}, {-1, 0}, {0, -1}};
  info.inputs = {"survey_1.pcap", "survey_1.nav"};
  info.build = {{"tool", "pitseg map build"}, {"points", "123456"}};
  config::save_map_info(dir.string(), info);
  write("map_yaml", "map.yaml", read_file(dir / "map.yaml"));
  fs::remove_all(dir);
  write("map_yaml", "minimal",
        text("format: pitseg-map\nformat_version: 1\norigin: {latitude_deg: 0, longitude_deg: 0, "
             "height_m: 0}\ncell_size_m: 1.0\ntile_cells: 64\ntiles: []\n"));
}

void tile_seeds() {
  // A 4x4-cell map of the synthetic road: real tiles, and their layers for the harness to wrap.
  test::Road road;
  test::MemoryTiles store;
  const core::MapMetadata meta = test::build_map(road, store, -2.0, 1.9, -2.0, 1.9, 0.5F, 4);
  Bytes s{0x00 | (0U << 2) | (1U << 4) | (1U << 6)};  // 4 cells, 0.5 m, window 2, radius 2 tiles
  std::size_t tiles = 0;
  for (const auto& [key, bytes] : store.bytes) {
    const unsigned kind = static_cast<unsigned>((key.first + 4) & 7) |
                          (static_cast<unsigned>((key.second + 4) & 7) << 3);
    record(s, tiles % 2 == 0 ? kind : (kind | 0x40U),
           tiles % 2 == 0 ? std::span<const std::uint8_t>(bytes)
                          : std::span<const std::uint8_t>(bytes).subspan(core::kTileHeaderSize));
    ++tiles;
  }
  u8(s, 0xFF);
  // Queries: update at the origin, cells and boundary look-ups around it.
  for (unsigned op : {0U, 1U, 2U | (3U << 2), 3U}) {
    u8(s, op);
    u32(s, static_cast<std::uint32_t>(-50));
    u32(s, 25);
  }
  write("map_tile", "road_4x4", s);
  (void)meta;
  Bytes empty{0x05};
  u8(empty, 0xFF);
  u8(empty, 0);
  u32(empty, 0);
  u32(empty, 0);
  write("map_tile", "no_tiles", empty);
}

void segmenter_seeds() {
  write("segmenter", "clean", Bytes{0, 0, 0, 0});
  Bytes biased{0x00, 30, static_cast<std::uint8_t>(-20), 50};
  write("segmenter", "biased_nav", biased);
  Bytes nan{0x00, 0, 0, 0};
  for (std::uint32_t i : {100U, 20000U, 40000U}) {
    u8(nan, 3);  // x, y, z = NaN
    u32(nan, i);
    u32(nan, 0x7FC00000U);
    u8(nan, 2);  // z = +Inf
    u32(nan, i + 1);
    u32(nan, 0x7F800000U);
  }
  u8(nan, 6);  // a packet of huge heights
  u32(nan, 30000);
  u32(nan, 0x4E6E6B28U);  // 1e9
  write("segmenter", "nan_inf_points", nan);
  write("segmenter", "fallback_no_map", Bytes{0x08, 0, 0, 0});
  write("segmenter", "online_update", Bytes{0x80, 5, 5, 5});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus folder>\n", argv[0]);
    return 2;
  }
  g_root = argv[1];
  rsm1_seeds();
  net_seeds();
  pcap_seeds();
  serial_seeds();
  can_seeds();
  cannelloni_seeds();
  yaml_seeds();
  tile_seeds();
  segmenter_seeds();
  return 0;
}
