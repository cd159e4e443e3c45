#pragma once
/// @file
/// `pitseg sim` behind the command line: builds the world of a scenario once, then writes the
/// survey and live recordings (docs/formats.md "A recording", docs/simulator.md). Output bytes
/// depend only on the scenario, the rig and the seed, never on the thread count.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "pitseg/core/rig.hpp"
#include "pitseg/sim/frame_generator.hpp"
#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/lidar_model.hpp"
#include "pitseg/sim/nav_model.hpp"
#include "pitseg/sim/object_scene.hpp"
#include "pitseg/sim/path.hpp"
#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/scan_pattern.hpp"
#include "pitseg/sim/scenario.hpp"
#include "pitseg/sim/terrain.hpp"
#include "pitseg/sim/truth_raster.hpp"
#include "pitseg/sim/vehicle_motion.hpp"
#include "pitseg/sim/world.hpp"

namespace pitseg::sim {

enum class RunKind : std::uint8_t { kSurvey, kLive };
[[nodiscard]] const char* to_string(RunKind k) noexcept;

struct SimOptions {
  std::optional<std::uint64_t> seed;    ///< overrides the scenario's seed
  std::optional<double> duration_s;     ///< overrides the live (and default survey) duration
  int threads = 2;                      ///< frame workers (output does not depend on it)
  std::string scenario_text;            ///< copied into each run as scenario.yaml
  std::string rig_text;                 ///< copied into each run as rig.yaml
};

struct RunSummary {
  RunKind kind = RunKind::kLive;
  std::string dir;
  std::size_t frames = 0;
  std::uint64_t valid_points = 0;
  std::size_t nav_epochs = 0;
  std::size_t can_frames = 0;
  double seconds = 0.0;  ///< wall time of write_run
};

class Simulator {
 public:
  /// Builds roads, paths, terrain, drives and objects. Throws on an inconsistent scenario.
  Simulator(Scenario scenario, core::Rig rig, SimOptions options);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// Writes one recording into dir (created). progress(done, total) after each frame.
  RunSummary write_run(RunKind kind, const std::string& dir,
                       const std::function<void(std::size_t, std::size_t)>& progress = {});

  /// One frame in memory (tests, previews). Thread-safe.
  void generate_frame(RunKind kind, std::size_t frame, FrameData& out) const;
  /// Top-down truth of the world as a drive sees it at time t (objects of that run included).
  [[nodiscard]] TruthRaster topdown_truth(RunKind kind, double t, double cell) const;

  [[nodiscard]] const Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const core::Rig& rig() const noexcept { return rig_; }
  [[nodiscard]] const RoadNetwork& roads() const noexcept { return *roads_; }
  [[nodiscard]] const TerrainModel& terrain_model() const noexcept { return *terrain_model_; }
  [[nodiscard]] const Heightfield& terrain() const noexcept { return *terrain_; }
  [[nodiscard]] const ObjectScene& objects() const noexcept { return *objects_; }
  [[nodiscard]] const World& world() const noexcept { return *world_; }
  [[nodiscard]] const ScanPattern& pattern() const noexcept { return *pattern_; }
  [[nodiscard]] const Path& path(RunKind k) const noexcept { return k == RunKind::kLive ? *live_path_ : *survey_path_; }
  [[nodiscard]] const PoseTable& poses(RunKind k) const noexcept { return k == RunKind::kLive ? live_poses_ : survey_poses_; }
  [[nodiscard]] const DriveSpec& drive(RunKind k) const noexcept { return k == RunKind::kLive ? scenario_.live : scenario_.survey; }
  [[nodiscard]] double duration(RunKind k) const noexcept;
  [[nodiscard]] std::size_t frame_count(RunKind k) const noexcept;
  [[nodiscard]] std::uint64_t seed() const noexcept { return seed_; }
  [[nodiscard]] std::uint64_t run_seed(RunKind k) const noexcept;
  [[nodiscard]] const Bounds& bounds() const noexcept { return bounds_; }
  [[nodiscard]] double world_build_seconds() const noexcept { return build_s_; }
  /// Sensor pose (map <- lidar) at t seconds since the run start.
  [[nodiscard]] Eigen::Isometry3d sensor_pose(RunKind k, double t) const;
  /// Map-frame positions of a generated frame's points as a decoder sees them (quantised
  /// range and angles, each firing at its own true pose); valid[i] = 0 for no return.
  void points_in_map(RunKind k, const FrameData& frame, std::vector<Eigen::Vector3d>& points,
                     std::vector<std::uint8_t>& valid) const;

 private:
  [[nodiscard]] const FrameGenerator& generator(RunKind k) const noexcept {
    return k == RunKind::kLive ? *live_gen_ : *survey_gen_;
  }
  void write_truth_extras(RunKind kind, const std::string& dir) const;

  Scenario scenario_;
  core::Rig rig_;
  SimOptions options_;
  std::uint64_t seed_ = 1;
  std::unique_ptr<RoadNetwork> roads_;
  std::unique_ptr<Path> live_path_, survey_path_;
  Bounds bounds_;
  std::unique_ptr<TerrainModel> terrain_model_;
  std::unique_ptr<Heightfield> terrain_;
  PoseTable live_poses_, survey_poses_;
  std::unique_ptr<ObjectScene> objects_;
  std::unique_ptr<World> world_;
  std::unique_ptr<ScanPattern> pattern_;
  std::unique_ptr<LidarModel> lidar_;
  std::unique_ptr<FrameGenerator> live_gen_, survey_gen_;
  double build_s_ = 0.0;
};

}  // namespace pitseg::sim
