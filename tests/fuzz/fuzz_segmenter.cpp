// The segmentation core on a synthetic haul road whose frame the fuzzer corrupts (garbage floats,
// NaN, Inf, flipped valid flags, absurd point times) and whose nav it biases: segment() must
// label every point with a well-formed label byte and give a consistent report.
//
// Input: one settings byte (bits 0-3: no ROI, no registration, no fallback, no map; bit 6: RTK
// float; bit 7: online map update, else a frozen map), three bytes of nav bias,
// then edits of [op byte][u32 index][u32 value]: op & 7 picks the field (x, y, z, all three,
// valid, time, a run of 125 points set to the value, the frame's first-packet time) at index
// % frame size.

#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/core/labels.hpp"
#include "pitseg/core/segmenter.hpp"
#include "support/synthetic_world.hpp"

namespace {

using namespace pitseg;

constexpr std::int64_t kT = 1'700'000'000'000'000;

struct Scene {
  test::Road road;
  test::MemoryTiles store;
  core::MapMetadata meta;
  core::Rig rig;
  core::Frame frame;
  Eigen::Isometry3d vehicle;
  Scene() {
    meta = test::build_map(road, store, -40, 120, -30, 29.9, 0.5F, 64);
    rig.vehicle_from_lidar.linear() = core::rotation_from_rpy_deg(0.0, 10.0, 0.0);
    rig.vehicle_from_lidar.translation() = Eigen::Vector3d(4.0, 0.0, 3.5);
    vehicle = test::road_pose(road, 20.0, 1.0);
    std::vector<std::uint8_t> truth, in_road;
    core::Frame full;
    test::make_frame(road, vehicle * rig.vehicle_from_lidar, full, truth, in_road, 55.0);
    // Every 3rd point: the same scene at a third of the cost per run.
    frame.resize(full.size() / 3);
    for (std::size_t i = 0; i < frame.size(); ++i) {
      frame.x()[i] = full.x()[3 * i];
      frame.y()[i] = full.y()[3 * i];
      frame.z()[i] = full.z()[3 * i];
      frame.intensity()[i] = full.intensity()[3 * i];
      frame.time_us()[i] = full.time_us()[3 * i];
      frame.valid()[i] = full.valid()[3 * i];
      frame.return_num()[i] = full.return_num()[3 * i];
    }
    frame.meta.stamp_utc_us = kT;
  }
};

// A segmenter with its own copy of the map. Variant bits: no ROI, no registration, no fallback,
// no map.
struct Variant {
  Variant(const Scene& scene, std::uint8_t bits, bool frozen) : store(scene.store) {
    core::SegmenterConfig config;
    config.use_roi = (bits & 1U) == 0;
    config.use_registration = (bits & 2U) == 0;
    config.use_fallback = (bits & 4U) == 0;
    config.background.frozen = frozen;
    core::PriorMapConfig map_config;
    map_config.max_loads_per_update = 100;
    if ((bits & 8U) == 0) map = std::make_unique<core::PriorMap>(scene.meta, store, map_config);
    segmenter = std::make_unique<core::Segmenter>(config, scene.rig, map.get());
  }
  test::MemoryTiles store;
  std::unique_ptr<core::PriorMap> map;
  std::unique_ptr<core::Segmenter> segmenter;
};

float as_float(std::uint32_t bits) {
  float f = 0.0F;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Scene scene;
  static core::Frame work;
  static std::vector<std::uint8_t> labels;
  fuzz::FuzzInput in(data, size);

  const std::uint8_t settings = in.u8();
  const std::uint8_t variant = settings & 0x0FU;
  const bool online_update = (settings & 0x80U) != 0;
  const core::NavFix fix = (settings & 0x40U) != 0 ? core::NavFix::kRtkFloat : core::NavFix::kRtkFixed;

  // Nav bias: up to ±1.3 m, ±1.3° on every axis pair.
  Eigen::Isometry3d nav = scene.vehicle;
  const auto bias = [&in] { return static_cast<double>(static_cast<std::int8_t>(in.u8())) / 100.0; };
  const double bx = bias(), bz = bias(), byaw = bias();
  nav.translation() += Eigen::Vector3d(bx, -bx, bz);
  nav.linear() = nav.linear() * core::rotation_from_rpy_deg(bz, -bz, byaw);
  core::PoseBuffer poses;
  for (int k = -4; k <= 8; ++k) {
    core::PoseSample s = test::sample_at(nav, kT + k * 50'000);
    s.fix = fix;
    (void)poses.push(s);
  }

  // The frame, corrupted.
  const core::Frame& base = scene.frame;
  work.resize(base.size());
  auto copy = [](auto dst, auto src) { std::copy(src.begin(), src.end(), dst.begin()); };
  auto& b = const_cast<core::Frame&>(base);  // spans only read
  copy(work.x(), b.x());
  copy(work.y(), b.y());
  copy(work.z(), b.z());
  copy(work.intensity(), b.intensity());
  copy(work.time_us(), b.time_us());
  copy(work.valid(), b.valid());
  copy(work.return_num(), b.return_num());
  work.meta = base.meta;
  const std::size_t n = work.size();
  for (int edits = 0; edits < 4096 && !in.empty(); ++edits) {
    const std::uint8_t op = in.u8();
    const std::size_t i = in.u32() % n;
    const std::uint32_t v = in.u32();
    const float f = as_float(v);
    switch (op & 7U) {
      case 0: work.x()[i] = f; break;
      case 1: work.y()[i] = f; break;
      case 2: work.z()[i] = f; break;
      case 3: work.x()[i] = work.y()[i] = work.z()[i] = f; break;
      case 4: work.valid()[i] = static_cast<std::uint8_t>(v); break;
      case 5: work.time_us()[i] = static_cast<std::int32_t>(v); break;
      case 6:
        for (std::size_t k = i; k < std::min(n, i + 125); ++k) work.z()[k] = f;
        break;
      default: work.meta.stamp_utc_us = kT + static_cast<std::int32_t>(v); break;
    }
  }

  // A frozen map is not changed by segment(), so its segmenter is kept from run to run (building
  // one costs far more than a frame); online updates get a fresh map and segmenter every time.
  static std::array<std::unique_ptr<Variant>, 16> kept;
  std::unique_ptr<Variant> fresh;
  Variant* v = nullptr;
  if (online_update) {
    fresh = std::make_unique<Variant>(scene, variant, false);
    v = fresh.get();
  } else {
    if (!kept[variant]) kept[variant] = std::make_unique<Variant>(scene, variant, true);
    v = kept[variant].get();
  }
  labels.assign(n, 0xEE);
  const core::FrameReport r = v->segmenter->segment(work.view(), poses, labels);

  std::uint32_t valid = 0, ground = 0, nonground = 0, unclassified = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint8_t l = labels[k];
    PITSEG_FUZZ_CHECK((l & 0x3CU) == 0);  // only the class bits, 0x40 and 0x80 are defined
    switch (core::label_class(l)) {
      case core::LabelClass::kInvalid: break;
      case core::LabelClass::kGround: ++ground; break;
      case core::LabelClass::kNonGround: ++nonground; break;
      case core::LabelClass::kUnclassified: ++unclassified; break;
    }
    if (core::label_class(l) != core::LabelClass::kInvalid) ++valid;
  }
  PITSEG_FUZZ_CHECK(r.ground == ground && r.nonground == nonground);
  PITSEG_FUZZ_CHECK(r.valid == valid);
  PITSEG_FUZZ_CHECK(r.ground + r.nonground + r.unclassified == r.valid);
  PITSEG_FUZZ_CHECK(r.pose.matrix().allFinite());
  return 0;
}
