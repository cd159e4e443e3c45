#include "pitseg/sim/simulator.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "pitseg/drivers/net/pcap_writer.hpp"
#include "pitseg/drivers/rsm1/encoder.hpp"
#include "pitseg/sim/nav_writer.hpp"
#include "pitseg/sim/random.hpp"
#include "pitseg/sim/truth_writer.hpp"

namespace pitseg::sim {

namespace {
constexpr std::uint32_t kSensorIp = 0xC0A801C8;  // 192.168.1.200
constexpr std::uint32_t kHostIp = 0xC0A80166;    // 192.168.1.102

// Arc length a drive covers in t seconds at its speed profile (no terrain needed).
double distance_covered(const Path& path, const DriveSpec& d, double t) {
  const double cruise = d.speed_kmh / 3.6;
  const double start = d.start_speed_kmh < 0.0 ? cruise : d.start_speed_kmh / 3.6;
  const auto v = path.speed_profile(cruise, start, d.max_lateral_accel, d.accel);
  double s = 0.0;
  const double dt = 0.01;
  for (double tt = 0.0; tt < t; tt += dt) {
    const auto i = std::min(static_cast<std::size_t>(s / Path::kStep) + 1, v.size() - 1);
    s = std::min(path.length(), s + v[i] * dt);
  }
  return s;
}

void grow(Bounds& b, double x, double y) {
  b.xmin = std::min(b.xmin, x);
  b.ymin = std::min(b.ymin, y);
  b.xmax = std::max(b.xmax, x);
  b.ymax = std::max(b.ymax, y);
}

Bounds empty_bounds() {
  const double inf = std::numeric_limits<double>::max();
  return {inf, inf, -inf, -inf};
}
}  // namespace

const char* to_string(RunKind k) noexcept { return k == RunKind::kLive ? "live" : "survey"; }

Simulator::~Simulator() = default;

Simulator::Simulator(Scenario scenario, core::Rig rig, SimOptions options)
    : scenario_(std::move(scenario)), rig_(std::move(rig)), options_(std::move(options)) {
  const auto t_start = std::chrono::steady_clock::now();
  if (options_.seed) scenario_.seed = *options_.seed;
  if (options_.duration_s) scenario_.duration_s = *options_.duration_s;
  seed_ = scenario_.seed;
  const auto errors = validate(scenario_);
  if (!errors.empty()) {
    std::string msg = "invalid scenario '" + scenario_.name + "':";
    for (const auto& e : errors) msg += "\n  " + e;
    throw std::invalid_argument(msg);
  }
  const std::uint64_t world_seed = hash_seed(seed_, 0x5011D);
  roads_ = std::make_unique<RoadNetwork>(scenario_.roads, world_seed);
  live_path_ = std::make_unique<Path>(*roads_, scenario_.live.route, scenario_.live.lane_offset_m);
  survey_path_ = std::make_unique<Path>(*roads_, scenario_.survey.route, scenario_.survey.lane_offset_m);

  // Terrain where the drives can see it, and only where roads shape it.
  Bounds view = empty_bounds();
  for (const RunKind k : {RunKind::kSurvey, RunKind::kLive}) {
    const Path& p = path(k);
    const double s_end = distance_covered(p, drive(k), duration(k) + 1.0) + drive(k).vehicle.wheelbase_m + 5.0;
    for (std::size_t i = 0; i < p.xs().size(); ++i) {
      if (static_cast<double>(i) * Path::kStep > s_end) break;
      grow(view, p.xs()[i], p.ys()[i]);
    }
  }
  const double m = scenario_.world.view_margin_m;
  view = {view.xmin - m, view.ymin - m, view.xmax + m, view.ymax + m};
  Bounds roads = empty_bounds();
  for (const Road& r : roads_->roads()) {
    for (std::size_t i = 0; i < r.stations(); ++i) grow(roads, r.station_x(i), r.station_y(i));
  }
  const double e = roads_->max_extent() + 10.0;
  bounds_ = {std::max(view.xmin, roads.xmin - e), std::max(view.ymin, roads.ymin - e),
             std::min(view.xmax, roads.xmax + e), std::min(view.ymax, roads.ymax + e)};
  if (bounds_.empty()) throw std::invalid_argument("the drives do not come near any road");
  const double cell = scenario_.world.cell_m;
  const double nodes = (bounds_.xmax - bounds_.xmin) * (bounds_.ymax - bounds_.ymin) / (cell * cell);
  if (nodes > 2.5e8) {
    throw std::invalid_argument("terrain of " + std::to_string(static_cast<long long>(nodes)) +
                                " cells is too large: raise world.cell_m or lower world.view_margin_m");
  }
  terrain_model_ = std::make_unique<TerrainModel>(scenario_, *roads_, world_seed);
  terrain_ = terrain_model_->build(bounds_, cell, options_.threads);

  live_poses_ = simulate_drive(scenario_.live, *live_path_, *terrain_, duration(RunKind::kLive),
                               hash_seed(seed_, 0x11FE));
  survey_poses_ = simulate_drive(scenario_.survey, *survey_path_, *terrain_,
                                 duration(RunKind::kSurvey), hash_seed(seed_, 0x5A4E));
  const double clearance = 0.5 * scenario_.live.vehicle.track_m + 1.0;
  objects_ = std::make_unique<ObjectScene>(scenario_, *roads_, *terrain_, world_seed,
                                           std::vector<const Path*>{live_path_.get()}, clearance);
  world_ = std::make_unique<World>(scenario_, *terrain_, *objects_, world_seed);
  pattern_ = std::make_unique<ScanPattern>(scenario_.lidar);
  lidar_ = std::make_unique<LidarModel>(scenario_.lidar);
  live_gen_ = std::make_unique<FrameGenerator>(*pattern_, *world_, *lidar_, live_poses_,
                                               rig_.vehicle_from_lidar, scenario_.start_utc_us,
                                               run_seed(RunKind::kLive), false);
  survey_gen_ = std::make_unique<FrameGenerator>(*pattern_, *world_, *lidar_, survey_poses_,
                                                 rig_.vehicle_from_lidar, scenario_.start_utc_us,
                                                 run_seed(RunKind::kSurvey), true);
  build_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
}

double Simulator::duration(RunKind k) const noexcept {
  if (k == RunKind::kSurvey && scenario_.survey_duration_s > 0.0) return scenario_.survey_duration_s;
  return scenario_.duration_s;
}

std::size_t Simulator::frame_count(RunKind k) const noexcept {
  return static_cast<std::size_t>(std::floor(duration(k) * 10.0 + 1e-9));
}

std::uint64_t Simulator::run_seed(RunKind k) const noexcept {
  return hash_seed(seed_, k == RunKind::kLive ? 0x1117EULL : 0x5E4BE7ULL);
}

Eigen::Isometry3d Simulator::sensor_pose(RunKind k, double t) const {
  return poses(k).at(t) * rig_.vehicle_from_lidar;
}

void Simulator::points_in_map(RunKind k, const FrameData& frame,
                              std::vector<Eigen::Vector3d>& points,
                              std::vector<std::uint8_t>& valid) const {
  constexpr std::size_t kN = ScanPattern::kFirings * ScanPattern::kChannels;
  points.assign(kN, Eigen::Vector3d::Zero());
  valid.assign(kN, 0);
  const std::int64_t t0 = generator(k).frame_start_us(frame.frame);
  for (std::size_t psn = 1; psn <= ScanPattern::kPackets; ++psn) {
    const std::uint8_t* pkt = frame.packets.data() + (psn - 1) * drivers::rsm1::kMsopLen;
    for (std::size_t b = 0; b < ScanPattern::kBlocks; ++b) {
      const std::size_t firing = (psn - 1) * ScanPattern::kBlocks + b;
      const std::int64_t tf_us = t0 + ScanPattern::packet_offset_us(psn) + ScanPattern::block_offset_us(b);
      const Eigen::Isometry3d pose =
          sensor_pose(k, static_cast<double>(tf_us - scenario_.start_utc_us) * 1e-6);
      for (std::size_t c = 0; c < ScanPattern::kChannels; ++c) {
        const std::uint16_t raw = drivers::rsm1::load_be16(pkt + drivers::rsm1::channel_offset(b, c));
        if (!LidarModel::raw_valid(raw)) continue;
        const auto& d = pattern_->direction(firing, c);
        const double r = raw * drivers::rsm1::kDistanceLsb;
        const std::size_t i = (psn - 1) * 125 + b * ScanPattern::kChannels + c;
        points[i] = pose * Eigen::Vector3d(r * d[0], r * d[1], r * d[2]);
        valid[i] = 1;
      }
    }
  }
}

void Simulator::generate_frame(RunKind kind, std::size_t frame, FrameData& out) const {
  FrameObjects scratch;
  generator(kind).generate(frame, scratch, out);
}

TruthRaster Simulator::topdown_truth(RunKind kind, double t, double cell) const {
  // The raster sits on the grid every map uses (cells at integer multiples of the cell size from
  // the ENU origin), so each truth sample is the centre of the map cell it scores; from the
  // terrain's own corner the samples were up to half a cell off the map cells' centres.
  const double x0 = std::floor(bounds_.xmin / cell) * cell, y0 = std::floor(bounds_.ymin / cell) * cell;
  const auto w = static_cast<std::size_t>(std::ceil((bounds_.xmax - x0) / cell));
  const auto h = static_cast<std::size_t>(std::ceil((bounds_.ymax - y0) / cell));
  TruthRaster r(x0, y0, cell, w, h);
  FrameObjects fo;
  objects_->prepare(t, t, kind == RunKind::kSurvey, fo);
  const double top = terrain_->max_height() + 50.0;
  const double d[3] = {0.0, 0.0, -1.0};
  for (std::size_t j = 0; j < h; ++j) {
    for (std::size_t i = 0; i < w; ++i) {
      const double o[3] = {x0 + (static_cast<double>(i) + 0.5) * cell, y0 + (static_cast<double>(j) + 0.5) * cell,
                           top};
      WorldHit hit;
      if (!terrain_->contains(o[0], o[1])) continue;
      if (!world_->cast(fo, o, d, 0.0, 1e4, t, hit)) continue;
      r.label(i, j) = static_cast<std::uint8_t>(hit.cls | (hit.drivable ? 0x80 : 0));
      r.semantic(i, j) = static_cast<std::uint16_t>(hit.semantic);
      r.z(i, j) = static_cast<float>(top - hit.t);
    }
  }
  return r;
}

RunSummary Simulator::write_run(RunKind kind, const std::string& dir,
                                const std::function<void(std::size_t, std::size_t)>& progress) {
  namespace fs = std::filesystem;
  const auto t_start = std::chrono::steady_clock::now();
  RunSummary sum;
  sum.kind = kind;
  sum.dir = dir;
  fs::create_directories(fs::path(dir) / "truth");
  TruthWriter truth(dir + "/truth");
  drivers::net::PcapWriter pcap({dir + "/lidar.pcap", true, 1, 0, 1500});
  drivers::rsm1::DifopInfo di;
  di.frame_rate = 10;
  di.sensor_ip = {192, 168, 1, 200};
  di.host_ip = {192, 168, 1, 102};
  di.mac = {0x40, 0x2C, 0x76, 0x08, 0x4A, 0xCC};
  di.msop_port = drivers::rsm1::kDefaultMsopPort;
  di.difop_port = drivers::rsm1::kDefaultDifopPort;
  const auto difop = drivers::rsm1::make_difop(di);
  std::int64_t next_difop_us = (scenario_.start_utc_us + 999'999) / 1'000'000 * 1'000'000;

  const std::size_t n = frame_count(kind);
  const auto workers = static_cast<std::size_t>(std::max(1, options_.threads));
  const std::size_t slots = 2 * workers;
  std::vector<FrameData> data(slots);
  std::vector<long long> ready(slots, -1);  // frame held by a slot, -1 = free
  std::mutex mu;
  std::condition_variable cv;
  std::atomic<std::size_t> next{0};
  std::size_t written = 0;
  std::exception_ptr failure;
  const FrameGenerator& gen = generator(kind);
  auto worker = [&] {
    FrameObjects scratch;
    FrameData local;
    for (;;) {
      const std::size_t f = next.fetch_add(1);
      if (f >= n) return;
      try {
        gen.generate(f, scratch, local);
      } catch (...) {
        std::lock_guard<std::mutex> lk(mu);
        if (!failure) failure = std::current_exception();
        cv.notify_all();
        return;
      }
      std::unique_lock<std::mutex> lk(mu);
      cv.wait(lk, [&] { return failure || (ready[f % slots] == -1 && f < written + slots); });
      if (failure) return;
      std::swap(data[f % slots], local);
      ready[f % slots] = static_cast<long long>(f);
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w) pool.emplace_back(worker);
  try {
    for (std::size_t f = 0; f < n; ++f) {
      FrameData fd;
      {
        std::unique_lock<std::mutex> lk(mu);
        cv.wait(lk, [&] { return failure || ready[f % slots] == static_cast<long long>(f); });
        if (failure) break;
        std::swap(fd, data[f % slots]);
        ready[f % slots] = -1;
        written = f + 1;
        cv.notify_all();
      }
      for (std::size_t p = 0; p < ScanPattern::kPackets; ++p) {
        const std::int64_t t = fd.packet_utc_us[p];
        while (next_difop_us <= t) {
          pcap.write_udp(kSensorIp, di.difop_port, kHostIp, di.difop_port, difop, next_difop_us * 1000);
          next_difop_us += 1'000'000;
        }
        const std::span<const std::uint8_t> payload(fd.packets.data() + p * drivers::rsm1::kMsopLen,
                                                    drivers::rsm1::kMsopLen);
        pcap.write_udp(kSensorIp, di.msop_port, kHostIp, di.msop_port, payload, t * 1000);
      }
      truth.write_frame(fd);
      sum.valid_points += fd.valid;
      ++sum.frames;
      if (progress) progress(f + 1, n);
    }
  } catch (...) {
    {
      std::lock_guard<std::mutex> lk(mu);
      if (!failure) failure = std::current_exception();
      cv.notify_all();
    }
  }
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
  pcap.close();

  // Navigation, poses, copies, extras.
  const double dur = duration(kind);
  const auto epochs = simulate_nav(drive(kind).nav, rig_, poses(kind), scenario_.start_utc_us, dur,
                                   hash_seed(run_seed(kind), 0xA7));
  sum.nav_epochs = epochs.size();
  sum.can_frames = write_nav(epochs, drive(kind).nav, rig_, dir);
  truth.write_frames_csv();
  truth.write_semantics_csv();
  truth.write_poses(poses(kind), scenario_.start_utc_us, dur);
  truth.write_nav_errors(epochs);
  write_truth_extras(kind, dir);
  auto copy_text = [&](const std::string& name, const std::string& text) {
    std::ofstream f(dir + "/" + name, std::ios::binary);
    if (!f) throw std::runtime_error(dir + "/" + name + ": cannot create");
    f << text;
  };
  copy_text("scenario.yaml", options_.scenario_text);
  copy_text("rig.yaml", options_.rig_text);
  {
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "# written by pitseg sim: what this recording was generated with\n"
                  "scenario: %s\nrun: %s\nseed: %llu\nduration_s: %.3f\nframes: %zu\n"
                  "start_utc_us: %lld\nterrain_bounds_m: [%.3f, %.3f, %.3f, %.3f]\n"
                  "terrain_cell_m: %.3f\nnav_epochs: %zu\ncan_frames: %zu\n",
                  scenario_.name.c_str(), to_string(kind), static_cast<unsigned long long>(seed_),
                  dur, sum.frames, static_cast<long long>(scenario_.start_utc_us), bounds_.xmin,
                  bounds_.ymin, bounds_.xmax, bounds_.ymax, scenario_.world.cell_m, sum.nav_epochs,
                  sum.can_frames);
    copy_text("sim_info.yaml", buf);
  }
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return sum;
}

void Simulator::write_truth_extras(RunKind kind, const std::string& dir) const {
  if (kind != RunKind::kSurvey) return;
  write_road_boundaries(*roads_, *terrain_, dir + "/truth/road_boundary.csv");
  topdown_truth(kind, 0.0, scenario_.world.truth_raster_m).write(dir + "/truth/topdown.raster");
}

}  // namespace pitseg::sim
