// The segmentation core on a 78,750-point frame, one thread (budget: median <= 2 ms, p99 <= 5 ms).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "core_fixture.hpp"

namespace {

using namespace pitseg;

using bench::steady_ns;
using Fixture = bench::CoreFixture;

Fixture& fixture() {
  static Fixture f;
  return f;
}

void run(benchmark::State& state, const core::SegmenterConfig& cfg) {
  Fixture& fx = fixture();
  core::PriorMapConfig mc;
  mc.max_loads_per_update = 100;
  core::PriorMap map(fx.meta, fx.store, mc);
  core::Segmenter seg(cfg, fx.rig, &map, &steady_ns);
  core::StageTimes sum;
  // Every frame's own time, for the budget's percentiles (the benchmark's time is a mean).
  std::vector<std::int64_t> totals;
  totals.reserve(1 << 20);
  {
    const core::FrameReport r0 = seg.segment(fx.frame.view(), fx.nav, fx.labels);
    state.SetLabel(std::string(core::to_string(r0.fallback)) + " reg " +
                   core::to_string(r0.registration.status) + " " + r0.registration.reason);
  }
  for (auto _ : state) {
    const core::FrameReport r = seg.segment(fx.frame.view(), fx.nav, fx.labels);
    benchmark::DoNotOptimize(r.ground);
    sum.deskew += r.times.deskew;
    sum.map += r.times.map;
    sum.roi += r.times.roi;
    sum.registration += r.times.registration;
    sum.background += r.times.background;
    if (totals.size() < totals.capacity()) totals.push_back(r.times.total);
  }
  if (!totals.empty()) {
    std::sort(totals.begin(), totals.end());
    const auto pct = [&](double p) {
      return static_cast<double>(totals[static_cast<std::size_t>(p * static_cast<double>(totals.size() - 1))]) / 1e3;
    };
    state.counters["p50_us"] = pct(0.50);
    state.counters["p99_us"] = pct(0.99);
  }
  const double n = static_cast<double>(state.iterations()) * 1e3;
  state.counters["deskew_us"] = static_cast<double>(sum.deskew) / n;
  state.counters["map_us"] = static_cast<double>(sum.map) / n;
  state.counters["roi_us"] = static_cast<double>(sum.roi) / n;
  state.counters["reg_us"] = static_cast<double>(sum.registration) / n;
  state.counters["bg_us"] = static_cast<double>(sum.background) / n;
}

void BM_FullFrame(benchmark::State& state) { run(state, core::SegmenterConfig{}); }
BENCHMARK(BM_FullFrame)->Unit(benchmark::kMillisecond);

// The map frozen (no online update): what the update costs.
void BM_FullFrameFrozenMap(benchmark::State& state) {
  core::SegmenterConfig c;
  c.background.frozen = true;
  run(state, c);
}
BENCHMARK(BM_FullFrameFrozenMap)->Unit(benchmark::kMillisecond);

void BM_BackgroundOnly(benchmark::State& state) {
  core::SegmenterConfig c;
  c.use_roi = false;
  c.use_registration = false;
  run(state, c);
}
BENCHMARK(BM_BackgroundOnly)->Unit(benchmark::kMillisecond);

void BM_RoiAndBackground(benchmark::State& state) {
  core::SegmenterConfig c;
  c.use_registration = false;
  run(state, c);
}
BENCHMARK(BM_RoiAndBackground)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {
void BM_Stage1Only(benchmark::State& state) {
  pitseg::core::SegmenterConfig c;
  c.registration.stage2 = false;
  run(state, c);
}
BENCHMARK(BM_Stage1Only)->Unit(benchmark::kMillisecond);
}  // namespace

// The runtime map on its own: one cell look-up (what background subtraction does per point) at
// pseudo-random positions over the loaded window, and the boundary points within the ROI window.
namespace {
void BM_MapCellQuery(benchmark::State& state) {
  Fixture& fx = fixture();
  core::PriorMapConfig mc;
  mc.max_loads_per_update = 100;
  core::PriorMap map(fx.meta, fx.store, mc);
  (void)map.load_all_near(20.0, 1.0);
  std::uint32_t s = 12345;
  float sum = 0;
  for (auto _ : state) {
    s = s * 1664525U + 1013904223U;  // LCG: positions the branch predictor cannot learn
    const float x = -30.0F + static_cast<float>(s >> 8U) * (200.0F / 16777216.0F);
    const float y = -25.0F + static_cast<float>(s & 0xFFU) * (50.0F / 256.0F);
    const core::CellRef c = map.cell(x, y);
    if (c.has_ground()) sum += c.tile->ground_z[c.index];
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_MapCellQuery)->Unit(benchmark::kNanosecond);

void BM_MapBoundaryNear(benchmark::State& state) {
  Fixture& fx = fixture();
  core::PriorMapConfig mc;
  mc.max_loads_per_update = 100;
  core::PriorMap map(fx.meta, fx.store, mc);
  (void)map.load_all_near(20.0, 1.0);
  std::vector<core::BoundaryPoint> out(8192);
  std::size_t n = 0;
  for (auto _ : state) {
    n = map.boundary_near(20.0F, 1.0F, 50.0F, out);
    benchmark::DoNotOptimize(n);
  }
  state.counters["points"] = static_cast<double>(n);
}
BENCHMARK(BM_MapBoundaryNear)->Unit(benchmark::kMicrosecond);

// The ROI step on its own (roi_us above also holds boundary_near): the fixture's berm lines
// around the vehicle, rasterised, filled and traced.
void BM_RoiExtract(benchmark::State& state) {
  Fixture& fx = fixture();
  core::PriorMapConfig mc;
  mc.max_loads_per_update = 100;
  core::PriorMap map(fx.meta, fx.store, mc);
  (void)map.load_all_near(20.0, 1.0);
  core::RoiExtractor roi;
  std::vector<core::BoundaryPoint> out(40'000);
  const std::size_t n = map.boundary_near(20.0F, 1.0F, roi.config().boundary_radius, out);
  const std::span<const core::BoundaryPoint> b(out.data(), n);
  core::RoiStats s;
  for (auto _ : state) {
    s = roi.extract(b, 20.0, 1.0, 0.0);
    benchmark::DoNotOptimize(s);
  }
  state.counters["points"] = static_cast<double>(n);
  state.counters["region_cells"] = static_cast<double>(s.region_cells);
}
BENCHMARK(BM_RoiExtract)->Unit(benchmark::kMicrosecond);
}  // namespace
