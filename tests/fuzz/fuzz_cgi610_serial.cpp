// CGI-610 serial stream: ASCII sentences and HCINSPVATZCB binary frames mixed, through
// StreamParser in arbitrary chunks and, as a reference, in one piece: the chunking must not
// change anything the parser reports. Usable samples must hold plausible values.
//
// Input: one config byte, then pieces of [kind byte][u16 length][bytes]. Kind & 3: 0 raw bytes,
// 1 a sentence `$<bytes>*hh\r\n` with the right checksum, 2 a binary frame AA CC 48 43 + bytes as
// header and payload with the length field and the CRC made right, 3 raw bytes fed one at a time.
// Kind >> 2 is where the piece is split between two feed() calls.

#include <cmath>
#include <cstring>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/drivers/cgi610/binary.hpp"
#include "pitseg/drivers/cgi610/gpchc.hpp"
#include "pitseg/drivers/cgi610/nmea.hpp"
#include "pitseg/drivers/cgi610/sentence.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"

namespace {

using namespace pitseg;
using namespace pitseg::drivers::cgi610;

struct Seen {
  std::int64_t utc_us;
  double latitude_deg, longitude_deg, height_m, heading_deg;
  std::uint8_t status;
  bool usable;
  friend bool operator==(const Seen& a, const Seen& b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
  }
};

class Collect final : public NavSink {
 public:
  void on_sample(const NavSample& s) noexcept override {
    Seen v{};  // zero the padding: compared with memcmp
    v.utc_us = s.utc_us;
    v.latitude_deg = s.latitude_deg;
    v.longitude_deg = s.longitude_deg;
    v.height_m = s.height_m;
    v.heading_deg = s.heading_deg;
    v.status = s.quality.status;
    v.usable = s.usable();
    samples.push_back(v);
    if (s.usable()) {
      PITSEG_FUZZ_CHECK(s.plausible);
      PITSEG_FUZZ_CHECK(std::isfinite(s.latitude_deg) && std::abs(s.latitude_deg) <= 90.0);
      PITSEG_FUZZ_CHECK(std::isfinite(s.longitude_deg) && std::abs(s.longitude_deg) <= 180.0);
      PITSEG_FUZZ_CHECK(std::isfinite(s.height_m));
      PITSEG_FUZZ_CHECK(std::isfinite(s.heading_deg) && std::isfinite(s.pitch_deg) &&
                        std::isfinite(s.roll_deg));
      PITSEG_FUZZ_CHECK(s.utc_us > 0);
    }
  }
  void on_gga(const GgaFix& f) noexcept override { gga.push_back(f.time_of_day_s); }
  void on_rmc(const RmcFix& f) noexcept override { rmc.push_back(f.utc_us); }
  std::vector<Seen> samples;
  std::vector<double> gga;
  std::vector<std::int64_t> rmc;
};

void put_hex(std::vector<std::uint8_t>& out, std::uint8_t v) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  out.push_back(static_cast<std::uint8_t>(kDigits[v >> 4]));
  out.push_back(static_cast<std::uint8_t>(kDigits[v & 0x0F]));
}

// The pure decoders on one piece, as a sentence and as a binary frame.
void decode_directly(std::span<const std::uint8_t> piece) {
  SentenceView view;
  const std::string_view line = pitseg::fuzz::as_text(piece);
  if (split_sentence(line, view) == SentenceStatus::kOk) {
    PITSEG_FUZZ_CHECK(view.count >= 1 && view.count <= kMaxFields);
    NavSample s;
    unsigned empty = 0;
    GgaFix gga;
    RmcFix rmc;
    switch (view.type) {
      case SentenceType::kGpchc:
      case SentenceType::kGpchcx: (void)decode_gpchc(view, DecodeOptions{}, s, empty); break;
      case SentenceType::kGga: (void)decode_gga(view, gga); break;
      case SentenceType::kRmc: (void)decode_rmc(view, rmc); break;
      case SentenceType::kOther: break;
    }
  }
  NavSample s;
  BinaryExtras extras;
  (void)decode_inspvatzcb(piece, DecodeOptions{}, s, &extras);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pitseg::fuzz::FuzzInput in(data, size);
  const std::uint8_t cfg = in.u8();
  StreamParserConfig config;
  config.leap_seconds = cfg & 0x1F;
  config.adopt_device_leap_seconds = (cfg & 0x20) != 0;
  config.max_binary_payload = (cfg & 0x40) != 0 ? 300 : 1024;

  Collect chunked_sink, whole_sink;
  StreamParser chunked(config, chunked_sink);
  std::vector<std::uint8_t> stream;
  std::vector<std::uint8_t> piece;
  while (!in.empty()) {
    const std::uint8_t kind = in.u8();
    const auto bytes = in.record();
    piece.clear();
    switch (kind & 3U) {
      case 1: {
        piece.push_back('$');
        piece.insert(piece.end(), bytes.begin(), bytes.end());
        piece.push_back('*');
        put_hex(piece, nmea_checksum(pitseg::fuzz::as_text(bytes)));
        piece.push_back('\r');
        piece.push_back('\n');
        break;
      }
      case 2: {
        piece.assign(kBinarySync.begin(), kBinarySync.end());
        piece.insert(piece.end(), bytes.begin(), bytes.end());
        piece.resize(std::max(piece.size(), kBinaryHeaderLen), 0);
        const std::size_t len = piece.size() - kBinaryHeaderLen;
        piece[binary_off::kLength] = static_cast<std::uint8_t>(len);
        piece[binary_off::kLength + 1] = static_cast<std::uint8_t>(len >> 8);
        const std::uint32_t crc = chc_crc32(piece);
        for (int k = 0; k < 4; ++k) piece.push_back(static_cast<std::uint8_t>(crc >> (8 * k)));
        break;
      }
      default: piece.assign(bytes.begin(), bytes.end()); break;
    }
    decode_directly(piece);
    const std::span<const std::uint8_t> p(piece);
    if ((kind & 3U) == 3) {
      for (std::size_t i = 0; i < p.size(); ++i) chunked.feed(p.subspan(i, 1));
    } else {
      const std::size_t cut = std::min<std::size_t>(kind >> 2, p.size());
      chunked.feed(p.first(cut));
      chunked.feed(p.subspan(cut));
    }
    stream.insert(stream.end(), piece.begin(), piece.end());
  }
  chunked.finish();

  StreamParser whole(config, whole_sink);
  whole.feed(stream);
  whole.finish();

  const StreamParserStats& a = chunked.stats();
  const StreamParserStats& b = whole.stats();
  PITSEG_FUZZ_CHECK(a.bytes == stream.size());
  PITSEG_FUZZ_CHECK(std::memcmp(&a, &b, sizeof a) == 0);
  PITSEG_FUZZ_CHECK(chunked_sink.samples == whole_sink.samples);
  PITSEG_FUZZ_CHECK(chunked_sink.gga.size() == whole_sink.gga.size());
  PITSEG_FUZZ_CHECK(chunked_sink.rmc == whole_sink.rmc);
  PITSEG_FUZZ_CHECK(chunked_sink.samples.size() ==
                    a.gpchc + a.gpchcx + a.binary_inspvatzcb);
  PITSEG_FUZZ_CHECK(chunked.leap_seconds() == whole.leap_seconds());
  return 0;
}
