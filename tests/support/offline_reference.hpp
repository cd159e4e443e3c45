#pragma once
// Test helper: what `pitseg run` computes on a recording, from drivers and core alone (so the
// daemon's threaded tests build quickly under the sanitizers): every frame of lidar.pcap through
// the Segmenter, with every nav epoch of the capture in the pose buffer.

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pitseg/config/map_files.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/core/segmenter.hpp"
#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/cgi610/can_decoder.hpp"
#include "pitseg/drivers/cgi610/pose_converter.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"

namespace pitseg::test {

using FrameLabels = std::map<std::uint64_t, std::vector<std::uint8_t>>;

inline std::vector<core::PoseSample> capture_poses(const std::filesystem::path& nav, const core::Rig& rig) {
  const drivers::cgi610::PoseConverter conv(rig);
  std::vector<core::PoseSample> out;
  struct Sink final : drivers::cgi610::NavSink {
    const drivers::cgi610::PoseConverter* conv = nullptr;
    std::vector<core::PoseSample>* out = nullptr;
    void on_sample(const drivers::cgi610::NavSample& s) noexcept override {
      try {
        out->push_back(conv->convert(s));
      } catch (...) {
      }
    }
  } sink;
  sink.conv = &conv;
  sink.out = &out;
  if (nav.string().ends_with(".candump.log")) {
    drivers::cgi610::CanConfig cc;
    cc.leap_seconds = rig.leap_seconds;
    drivers::cgi610::CanEpochAssembler a(cc);
    std::ifstream in(nav);
    std::string line;
    drivers::cgi610::NavSample s;
    while (std::getline(in, line)) {
      drivers::can::CanFrame f;
      if (drivers::can::parse_candump_line(line, f) == drivers::can::CandumpLine::kFrame && a.add(f, s)) {
        sink.on_sample(s);
      }
    }
    if (a.flush(s)) sink.on_sample(s);
  } else {
    drivers::cgi610::StreamParserConfig pc;
    pc.leap_seconds = rig.leap_seconds;
    drivers::cgi610::StreamParser p(pc, sink);
    std::ifstream in(nav, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    p.feed({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
    p.finish();
  }
  return out;
}

// Labels per frame; map_dir "" = no map.
inline FrameLabels offline_labels(const std::filesystem::path& rec, const std::string& nav_file,
                                  const std::string& map_dir = "") {
  const core::Rig rig = config::load_rig((rec / "rig.yaml").string());
  const std::vector<core::PoseSample> samples = capture_poses(rec / nav_file, rig);
  core::PoseBufferConfig pbc;
  pbc.capacity = samples.size() + 2;
  core::PoseBuffer poses(pbc);
  for (const auto& s : samples) (void)poses.push(s);
  std::unique_ptr<config::FileTileLoader> loader;
  std::unique_ptr<core::PriorMap> map;
  if (!map_dir.empty()) {
    loader = std::make_unique<config::FileTileLoader>(map_dir);
    map = std::make_unique<core::PriorMap>(config::load_map_info(map_dir).meta, *loader);
  }
  core::Segmenter seg(core::SegmenterConfig{}, rig, map.get());
  // The tile schedule pitsegd and `pitseg run` follow (core::Segmenter::prefetch_map).
  if (!poses.empty()) (void)seg.prefetch_map_at(poses.oldest().position.x(), poses.oldest().position.y());

  struct Sink final : drivers::rsm1::FrameSink {
    core::Frame a, b;
    core::Frame* free_frame = &a;
    std::vector<core::Frame*> ready;
    core::Frame* acquire_frame() noexcept override {
      core::Frame* f = free_frame;
      free_frame = f == &a ? &b : &a;
      return f;
    }
    void frame_ready(core::Frame& f) noexcept override { ready.push_back(&f); }
  } sink;
  drivers::rsm1::Receiver rx({}, sink);
  drivers::net::PcapSource src({(rec / "lidar.pcap").string(), {6699, 7788}, 0.0});
  FrameLabels out;
  std::vector<std::uint8_t> buf(core::kMaxPointsPerFrame);
  auto drain = [&] {
    for (core::Frame* f : sink.ready) {
      const std::span<std::uint8_t> l(buf.data(), f->size());
      (void)seg.segment(f->view(), poses, l);
      (void)seg.prefetch_map();
      out[f->meta.sequence].assign(l.begin(), l.end());
    }
    sink.ready.clear();
  };
  drivers::net::Datagram d;
  while (src.next(d, std::chrono::milliseconds(0)) == drivers::net::ReadStatus::kOk) {
    rx.on_datagram(d);
    drain();
  }
  rx.flush();
  drain();
  return out;
}

// A label folder's NNNNNN.label files.
inline FrameLabels read_label_folder(const std::filesystem::path& dir) {
  FrameLabels out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!name.ends_with(".label")) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[std::stoull(name)].assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return out;
}

}  // namespace pitseg::test
