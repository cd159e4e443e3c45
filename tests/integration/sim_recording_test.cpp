// pitseg sim end to end on short drives: the pcap decodes with our own M1 driver into complete
// frames whose valid points are exactly the truth's non-zero classes; the truth makes physical
// sense (ground on the true surface, objects non-ground, puddles silent); the nav logs decode
// with the CGI-610 driver to the true pose; the survey has its boundaries and raster; and the
// bytes depend on the seed only, never on the thread count.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "pitseg/core/labels.hpp"
#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/cgi610/pose_converter.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"
#include "pitseg/sim/simulator.hpp"
#include "pitseg/sim/truth_raster.hpp"
#include "pitseg/sim/truth_writer.hpp"
#include "support/frame_sink.hpp"
#include "support/nav_collect.hpp"
#include "support/sim_fixture.hpp"

namespace pitseg::sim {
namespace {

constexpr std::size_t kPoints = 78'750;

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  const std::string s = test::read_file(path);
  return {s.begin(), s.end()};
}

std::vector<std::uint16_t> read_sem(const std::string& path) {
  const auto b = read_bytes(path);
  std::vector<std::uint16_t> v(b.size() / 2);
  for (std::size_t i = 0; i < v.size(); ++i) {
    v[i] = static_cast<std::uint16_t>(b[2 * i] | (b[2 * i + 1] << 8));
  }
  return v;
}

struct Decoded {
  std::vector<test::FrameCopy> frames;
  drivers::rsm1::ReceiverStats rx;
  drivers::rsm1::AssemblerStats as;
};

Decoded decode(const std::string& pcap) {
  Decoded out;
  test::CollectingSink sink(2);
  drivers::rsm1::Receiver rx({}, sink);
  drivers::net::PcapSource src({pcap, {6699, 7788}, 0.0});
  drivers::net::Datagram d;
  while (src.next(d, std::chrono::milliseconds(0)) == drivers::net::ReadStatus::kOk) rx.on_datagram(d);
  rx.flush();
  out.frames = std::move(sink.delivered);
  out.rx = rx.stats();
  out.as = rx.assembler_stats();
  return out;
}

class SimRecording : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<test::TempDir>("sim_rec");
    SimOptions o;
    o.threads = 2;
    o.scenario_text = test::read_file(test::scenario_path("straight_haul"));
    o.rig_text = test::read_file(test::rig_path());
    Scenario sc = test::small_scenario("straight_haul", 0.5, 0.2, 120.0);
    // Start where the objects are, so the frames see trucks, people, cones and rocks.
    sc.live.route[0].from_m = 95.0;
    sc.survey.route[0].from_m = 95.0;
    sim_ = std::make_unique<Simulator>(sc, test::shipped_rig(), o);
    live_ = sim_->write_run(RunKind::kLive, dir_->str() + "/live");
    survey_ = sim_->write_run(RunKind::kSurvey, dir_->str() + "/survey");
    decoded_ = std::make_unique<Decoded>(decode(dir_->str() + "/live/lidar.pcap"));
  }
  static void TearDownTestSuite() {
    decoded_.reset();
    sim_.reset();
    dir_.reset();
  }
  static std::string live(const std::string& f) { return dir_->str() + "/live/" + f; }
  static std::string survey(const std::string& f) { return dir_->str() + "/survey/" + f; }

  static std::unique_ptr<test::TempDir> dir_;
  static std::unique_ptr<Simulator> sim_;
  static RunSummary live_, survey_;
  static std::unique_ptr<Decoded> decoded_;
};
std::unique_ptr<test::TempDir> SimRecording::dir_;
std::unique_ptr<Simulator> SimRecording::sim_;
RunSummary SimRecording::live_;
RunSummary SimRecording::survey_;
std::unique_ptr<Decoded> SimRecording::decoded_;

TEST_F(SimRecording, WritesTheRecordingLayout) {
  for (const char* f : {"lidar.pcap", "nav.gpchc", "nav.candump.log", "rig.yaml", "scenario.yaml",
                        "sim_info.yaml", "truth/frames.csv", "truth/semantics.csv", "truth/poses.csv",
                        "truth/nav_errors.csv", "truth/000000.label", "truth/000004.sem"}) {
    EXPECT_TRUE(std::filesystem::exists(live(f))) << f;
  }
  EXPECT_TRUE(std::filesystem::exists(survey("truth/road_boundary.csv")));
  EXPECT_TRUE(std::filesystem::exists(survey("truth/topdown.raster")));
  EXPECT_EQ(std::filesystem::file_size(live("truth/000000.label")), kPoints);
  EXPECT_EQ(std::filesystem::file_size(live("truth/000000.sem")), 2 * kPoints);
  EXPECT_EQ(test::read_file(live("rig.yaml")), test::read_file(test::rig_path()));
  EXPECT_EQ(live_.frames, 5U);
  EXPECT_EQ(live_.nav_epochs, 10U);
  EXPECT_EQ(live_.can_frames, 150U);
  // 200 Hz poses over [0, 0.5 s].
  std::istringstream poses(test::read_file(live("truth/poses.csv")));
  std::string line;
  std::size_t n = 0;
  while (std::getline(poses, line)) ++n;
  EXPECT_EQ(n, 1U + 101U);
}

TEST_F(SimRecording, PcapDecodesIntoCompleteFramesWithOurDriver) {
  const Decoded& d = *decoded_;
  ASSERT_EQ(d.frames.size(), 5U);
  EXPECT_EQ(d.rx.msop, 5U * 630U);
  EXPECT_EQ(d.rx.difop, 1U);
  EXPECT_EQ(d.rx.msop_wrong_length + d.rx.msop_wrong_magic + d.rx.other_port, 0U);
  EXPECT_EQ(d.as.points_out_of_range + d.as.points_implausible, 0U);
  const Scenario& sc = sim_->scenario();
  for (std::size_t f = 0; f < d.frames.size(); ++f) {
    const core::FrameMeta& m = d.frames[f].meta;
    EXPECT_TRUE(m.complete) << f;
    EXPECT_FALSE(m.partial_start) << "the first frame starts at psn 1";
    EXPECT_EQ(d.frames[f].valid.size(), kPoints);
    EXPECT_EQ(m.packets_received, 630U);
    EXPECT_EQ(m.stamp_utc_us, sc.start_utc_us + static_cast<std::int64_t>(f) * 100'000);
    EXPECT_EQ(m.return_mode, core::ReturnMode::kStrongest);
    EXPECT_EQ(m.sync_mode, core::TimeSyncMode::kPtp);
    EXPECT_EQ(m.temperature_c, 38);
    // The last point is about one frame period after the first.
    EXPECT_NEAR(static_cast<double>(m.last_point_utc_us - m.stamp_utc_us), 99'994.0, 50.0);
  }
}

TEST_F(SimRecording, TruthAgreesWithDecodedPointsPointByPoint) {
  const Decoded& d = *decoded_;
  std::istringstream csv(test::read_file(live("truth/frames.csv")));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "frame,stamp_utc_us,points,valid_points,fallback,registration");
  for (std::size_t f = 0; f < d.frames.size(); ++f) {
    const auto labels = read_bytes(live("truth/" + frame_name(f) + ".label"));
    ASSERT_EQ(labels.size(), kPoints);
    std::uint32_t truth_valid = 0;
    for (std::size_t i = 0; i < kPoints; ++i) {
      const bool valid = d.frames[f].valid[i] != 0;
      const bool has_class = core::label_class(labels[i]) != core::LabelClass::kInvalid;
      ASSERT_EQ(valid, has_class) << "frame " << f << " point " << i;
      truth_valid += has_class ? 1U : 0U;
    }
    EXPECT_EQ(truth_valid, d.frames[f].meta.valid_points);
    ASSERT_TRUE(std::getline(csv, line));
    char buf[128];
    std::snprintf(buf, sizeof buf, "%zu,%lld,78750,%u,0,truth", f,
                  static_cast<long long>(d.frames[f].meta.stamp_utc_us), truth_valid);
    EXPECT_EQ(line, buf);
  }
}

TEST_F(SimRecording, TruthMakesPhysicalSense) {
  const Decoded& d = *decoded_;
  const Heightfield& hf = sim_->terrain();
  const Scenario& sc = sim_->scenario();
  std::size_t ground = 0, ground_far = 0, objects = 0, ignore = 0, drivable_mismatch = 0;
  double sum_abs = 0.0;
  std::array<std::size_t, kSemanticCount> per_sem{};
  std::size_t puddle_rays = 0;
  for (std::size_t f = 0; f < d.frames.size(); ++f) {
    const auto labels = read_bytes(live("truth/" + frame_name(f) + ".label"));
    const auto sems = read_sem(live("truth/" + frame_name(f) + ".sem"));
    const test::FrameCopy& fr = d.frames[f];
    for (std::size_t i = 0; i < kPoints; ++i) {
      const auto sem = static_cast<Semantic>(sems[i]);
      if (sem == Semantic::kPuddle) {
        ++puddle_rays;
        EXPECT_EQ(fr.valid[i], 0) << "water returns nothing";
      }
      if (fr.valid[i] == 0) continue;
      ++per_sem[sems[i]];
      // The decoded point in the map frame, at its own firing time.
      const double t = static_cast<double>(fr.meta.stamp_utc_us + fr.time_us[i] - sc.start_utc_us) * 1e-6;
      const Eigen::Vector3d p = sim_->sensor_pose(RunKind::kLive, t) * Eigen::Vector3d(fr.x[i], fr.y[i], fr.z[i]);
      const auto cls = core::label_class(labels[i]);
      if (cls == core::LabelClass::kGround) {
        ASSERT_TRUE(is_flat_terrain(sem)) << semantic_name(sem);
        const double dz = p.z() - hf.height(p.x(), p.y());
        sum_abs += std::abs(dz);
        ++ground;
        if (std::abs(dz) > 0.15) ++ground_far;
      }
      if (is_object(sem)) {
        EXPECT_EQ(cls, core::LabelClass::kNonGround) << semantic_name(sem);
        ++objects;
      }
      if (sem == Semantic::kBerm || sem == Semantic::kWall || sem == Semantic::kPile) {
        EXPECT_TRUE(cls == core::LabelClass::kNonGround || cls == core::LabelClass::kUnclassified)
            << semantic_name(sem) << " is never ground (its toe band is ignored)";
      }
      if (cls == core::LabelClass::kUnclassified) {
        ++ignore;
        EXPECT_TRUE(sem == Semantic::kBerm || sem == Semantic::kShoulder || sem == Semantic::kBenchFloor ||
                    sem == Semantic::kWall || sem == Semantic::kPile)
            << semantic_name(sem);
      }
      // 0x80 marks points over the true drivable road.
      if (sem != Semantic::kDust && hf.contains(p.x(), p.y())) {
        const bool truth_drv = core::label_in_roi(labels[i]);
        // Compare away from the road edge only (noise moves points across it).
        double x0 = p.x(), y0 = p.y();
        bool all_same = true;
        for (const double dx : {-0.3, 0.3}) {
          for (const double dy : {-0.3, 0.3}) {
            all_same = all_same && (((hf.flags_at(x0 + dx, y0 + dy) & kFlagDrivable) != 0) == truth_drv);
          }
        }
        if (!all_same) continue;
        if (((hf.flags_at(x0, y0) & kFlagDrivable) != 0) != truth_drv) ++drivable_mismatch;
      }
    }
  }
  ASSERT_GT(ground, 100'000U);
  EXPECT_LT(sum_abs / static_cast<double>(ground), 0.03) << "mean |dz| of truth ground to the surface";
  EXPECT_LT(static_cast<double>(ground_far) / static_cast<double>(ground), 0.002);
  EXPECT_GT(objects, 500U) << "trucks, pickup, people, cones, rocks are seen";
  EXPECT_GT(ignore, 50U) << "berm toes";
  EXPECT_EQ(drivable_mismatch, 0U);
  EXPECT_GT(per_sem[static_cast<std::size_t>(Semantic::kBerm)], 1000U);
  EXPECT_GT(per_sem[static_cast<std::size_t>(Semantic::kHaulTruck)], 100U);
  EXPECT_GT(per_sem[static_cast<std::size_t>(Semantic::kRock)], 20U);
  EXPECT_GT(puddle_rays, 0U) << "the listed puddle is in view";
}

TEST_F(SimRecording, RoadPlaneFromTruthGroundPointsMatchesTheScenario) {
  // Crossfall and grade fitted to the decoded truth-ground points on the running surface.
  const Decoded& d = *decoded_;
  const Scenario& sc = sim_->scenario();
  const Road& road = sim_->roads().road("main");
  std::vector<double> dd, ss, zz;
  for (std::size_t f = 0; f < d.frames.size(); ++f) {
    const auto labels = read_bytes(live("truth/" + frame_name(f) + ".label"));
    const auto sems = read_sem(live("truth/" + frame_name(f) + ".sem"));
    const test::FrameCopy& fr = d.frames[f];
    for (std::size_t i = 0; i < kPoints; i += 3) {
      if (core::label_class(labels[i]) != core::LabelClass::kGround) continue;
      if (static_cast<Semantic>(sems[i]) != Semantic::kRoad) continue;
      const double t = static_cast<double>(fr.meta.stamp_utc_us + fr.time_us[i] - sc.start_utc_us) * 1e-6;
      const Eigen::Vector3d p = sim_->sensor_pose(RunKind::kLive, t) * Eigen::Vector3d(fr.x[i], fr.y[i], fr.z[i]);
      const RoadCoord c = road.project(p.x(), p.y(), road.nearest_station(p.x(), p.y()));
      if (std::abs(c.d) > 10.0) continue;
      dd.push_back(c.d);
      ss.push_back(c.s);
      zz.push_back(p.z());
    }
  }
  ASSERT_GT(zz.size(), 5000U);
  // z = a + b d + c s by least squares.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < zz.size(); ++i) {
    const Eigen::Vector3d f(1.0, dd[i], ss[i]);
    ata += f * f.transpose();
    rhs += f * zz[i];
  }
  const Eigen::Vector3d x = ata.ldlt().solve(rhs);
  EXPECT_NEAR(100.0 * x[1], sc.roads[0].crossfall_pct, 0.5);
  EXPECT_NEAR(100.0 * x[2], road.grade(120.0) * 100.0, 0.4);
}

TEST_F(SimRecording, NavLogsDecodeToTheTruePose) {
  const core::Rig rig = test::shipped_rig();
  test::CollectingNavSink sink;
  drivers::cgi610::StreamParser parser({}, sink);
  const std::string bytes = test::read_file(live("nav.gpchc"));
  parser.feed(test::as_bytes(bytes));
  parser.finish();
  EXPECT_EQ(parser.stats().checksum_errors, 0U);
  ASSERT_EQ(sink.samples.size(), 10U);
  const drivers::cgi610::PoseConverter conv(rig);
  const Scenario& sc = sim_->scenario();
  for (const auto& s : sink.samples) {
    const core::PoseSample p = conv.convert(s);
    ASSERT_TRUE(p.usable);
    EXPECT_EQ(p.fix, core::NavFix::kRtkFixed);
    const double t = static_cast<double>(s.utc_us - sc.start_utc_us) * 1e-6;
    const Eigen::Isometry3d truth = sim_->poses(RunKind::kLive).at(t);
    EXPECT_LT((p.position - truth.translation()).norm(), 0.08) << "RTK fixed, cm noise";
    const double ang = Eigen::AngleAxisd(p.rotation.toRotationMatrix().transpose() * truth.linear()).angle();
    EXPECT_LT(ang * 180.0 / 3.14159265, 0.25);
    EXPECT_NEAR(s.speed_mps, sc.live.speed_kmh / 3.6, 0.3);
  }
  // The CAN log carries the same epochs.
  std::istringstream can(test::read_file(live("nav.candump.log")));
  std::string line;
  std::size_t frames = 0, time_frames = 0;
  while (std::getline(can, line)) {
    drivers::can::CanFrame fr;
    ASSERT_EQ(drivers::can::parse_candump_line(line, fr), drivers::can::CandumpLine::kFrame) << line;
    ++frames;
    time_frames += fr.id == 0x320 ? 1U : 0U;
  }
  EXPECT_EQ(frames, 150U);
  EXPECT_EQ(time_frames, 10U);
}

TEST_F(SimRecording, SurveyHasBoundariesRasterAndNoTransients) {
  const TruthRaster r = TruthRaster::read(survey("truth/topdown.raster"));
  EXPECT_DOUBLE_EQ(r.cell(), sim_->scenario().world.truth_raster_m);
  // On the map grid: the origin is a whole number of cells from the ENU origin, so a sample
  // lies at the centre of the map cell it scores.
  EXPECT_DOUBLE_EQ(r.origin_x() / r.cell(), std::round(r.origin_x() / r.cell()));
  EXPECT_DOUBLE_EQ(r.origin_y() / r.cell(), std::round(r.origin_y() / r.cell()));
  const Road& road = sim_->roads().road("main");
  double x = 0, y = 0;
  road.to_world(140.0, -6.0, x, y);
  EXPECT_EQ(r.label_at(x, y) & 0x83, 0x81) << "road: ground, drivable";
  road.to_world(140.0, road.half_width(140.0, 1) + 0.6 + 1.5, x, y);
  EXPECT_EQ(r.label_at(x, y) & 0x03, 2) << "berm: non-ground";
  // Today's 1.4 m rock is in the live world's raster, not in the survey's.
  road.to_world(160.0, 1.5, x, y);
  EXPECT_EQ(r.label_at(x, y) & 0x03, 1) << "the rock fell after the survey";
  const TruthRaster live_r = sim_->topdown_truth(RunKind::kLive, 0.2, 0.25);
  std::size_t i = 0, j = 0;
  ASSERT_TRUE(live_r.cell_of(x, y, i, j));
  EXPECT_EQ(static_cast<Semantic>(live_r.semantic(i, j)), Semantic::kRock);
  EXPECT_EQ(live_r.label(i, j) & 0x83, 0x82) << "a rock on the road: non-ground, over the drivable road";
  EXPECT_GT(live_r.z(i, j), r.z(static_cast<std::size_t>((x - r.origin_x()) / r.cell()),
                               static_cast<std::size_t>((y - r.origin_y()) / r.cell())) + 0.5F);
  // Road boundaries: toe lines on both sides, roughly parallel to the road.
  std::istringstream csv(test::read_file(survey("truth/road_boundary.csv")));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "road,side,piece,x,y,z");
  std::size_t left = 0, right = 0;
  while (std::getline(csv, line)) {
    double bx = 0, by = 0, bz = 0;
    char side[8] = {};
    int piece = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "main,%5[^,],%d,%lf,%lf,%lf", side, &piece, &bx, &by, &bz), 5) << line;
    const RoadCoord c = road.project(bx, by, road.nearest_station(bx, by));
    const int sd = std::string(side) == "left" ? 1 : -1;
    EXPECT_NEAR(std::abs(c.d), road.half_width(c.s, sd) + road.side(sd).shoulder_m, 0.05);
    (sd > 0 ? left : right)++;
  }
  EXPECT_GT(left, 100U);
  EXPECT_GT(right, 100U);
  // Survey frames decode too and see no rocks or trucks.
  const Decoded sd = decode(survey("lidar.pcap"));
  ASSERT_EQ(sd.frames.size(), 5U);
  const auto sems = read_sem(survey("truth/000002.sem"));
  for (std::size_t k = 0; k < kPoints; ++k) {
    const auto s = static_cast<Semantic>(sems[k]);
    if (sd.frames[2].valid[k] == 0) continue;
    EXPECT_TRUE(s != Semantic::kRock && s != Semantic::kHaulTruck && s != Semantic::kPerson) << semantic_name(s);
  }
}

TEST(SimDeterminism, SameSeedSameBytesWhateverTheThreads) {
  const test::TempDir dir("sim_det");
  auto run = [&](std::uint64_t seed, int threads, const std::string& sub) {
    SimOptions o;
    o.threads = threads;
    o.seed = seed;
    o.scenario_text = "x";
    o.rig_text = "y";
    Simulator sim(test::small_scenario("narrow_curves", 0.3, 0.25, 40.0), test::shipped_rig(), o);
    sim.write_run(RunKind::kLive, dir.str() + "/" + sub);
    return test::tree_hash(dir.str() + "/" + sub);
  };
  const std::uint64_t a = run(5, 1, "a");
  const std::uint64_t b = run(5, 2, "b");
  const std::uint64_t c = run(6, 2, "c");
  EXPECT_EQ(a, b) << "thread count changed the output";
  EXPECT_NE(a, c) << "a different seed gives a different recording";
  EXPECT_EQ(test::file_hash(dir.str() + "/a/lidar.pcap"), test::file_hash(dir.str() + "/b/lidar.pcap"));
  EXPECT_NE(test::file_hash(dir.str() + "/a/lidar.pcap"), test::file_hash(dir.str() + "/c/lidar.pcap"));
  EXPECT_NE(test::file_hash(dir.str() + "/a/nav.gpchc"), test::file_hash(dir.str() + "/c/nav.gpchc"));
}

}  // namespace
}  // namespace pitseg::sim
