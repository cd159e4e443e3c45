#include "common/nav_loader.hpp"

#include <fstream>
#include <stdexcept>

#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/cgi610/can_decoder.hpp"
#include "pitseg/drivers/cgi610/capture_source.hpp"
#include "pitseg/drivers/cgi610/pose_converter.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"

namespace pitseg::tools {

namespace cgi = drivers::cgi610;
namespace can = drivers::can;

NavFormat detect_nav_format(const std::string& path) {
  return can::looks_like_candump_log(path) ? NavFormat::kCandump : NavFormat::kSerial;
}

namespace {

class Collect final : public cgi::NavSink {
 public:
  Collect(const cgi::PoseConverter& c, NavLoadResult& r) : conv_(c), r_(r) {}
  void on_sample(const cgi::NavSample& s) noexcept override {
    ++r_.samples;
    core::PoseSample p = conv_.convert(s);
    if (p.usable) ++r_.usable;
    try {
      r_.poses.push_back(p);
    } catch (...) {
    }
  }

 private:
  const cgi::PoseConverter& conv_;
  NavLoadResult& r_;
};

}  // namespace

NavLoadResult load_nav_poses(const std::string& path, const core::Rig& rig, const NavLoadOptions& o) {
  NavLoadResult r;
  if (o.format == "auto") {
    r.format = detect_nav_format(path);
  } else if (o.format == "candump") {
    r.format = NavFormat::kCandump;
  } else if (o.format == "serial") {
    r.format = NavFormat::kSerial;
  } else {
    throw std::invalid_argument("navigation format must be auto, serial or candump");
  }
  const cgi::PoseConverter conv(rig);
  Collect sink(conv, r);
  if (r.format == NavFormat::kSerial) {
    cgi::StreamParserConfig pc;
    pc.leap_seconds = rig.leap_seconds;
    cgi::StreamParser parser(pc, sink);
    cgi::CaptureSource src({path, 0.0, 1 << 16});
    drivers::serial::ByteChunk chunk;
    while (src.read(chunk, std::chrono::milliseconds(0)) == drivers::serial::ReadStatus::kOk) {
      parser.feed(chunk.bytes);
    }
    parser.finish();
  } else {
    cgi::CanConfig cc = o.can;
    cc.leap_seconds = rig.leap_seconds;
    can::CandumpSourceConfig sc;
    sc.path = path;
    can::CandumpFileSource src(sc);
    cgi::CanEpochAssembler assembler(cc);
    can::CanFrame f;
    cgi::NavSample s;
    while (src.next(f, std::chrono::milliseconds(0)) == can::ReadStatus::kOk) {
      if (assembler.add(f, s)) sink.on_sample(s);
    }
    if (assembler.flush(s)) sink.on_sample(s);
  }
  return r;
}

}  // namespace pitseg::tools
