#pragma once
/// @file
/// The mine's terrain as a function of (x, y): road running surfaces (crossfall, crown,
/// undulation, ruts, potholes, washboard, puddles), shoulders, berms, pit walls and drops with
/// benches, spoil piles; and its discretisation into a Heightfield with semantic ids and
/// ground-truth flags (docs/simulator.md "What counts as ground").

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/scenario.hpp"
#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

/// A lidar point on a road (or puddle) node is ground up to this surface slope at the hit
/// (docs/simulator.md): pothole walls reach about 51°. A steeper hit is a cliff within one
/// height-field cell (a wall rising from the road edge): non-ground, the face's semantic.
inline constexpr double kRoadMaxSlopeDeg = 60.0;

/// Axis-aligned rectangle in ENU metres.
struct Bounds {
  double xmin = 0.0, ymin = 0.0, xmax = 0.0, ymax = 0.0;
  [[nodiscard]] bool empty() const noexcept { return xmax <= xmin || ymax <= ymin; }
};

/// One terrain sample.
struct TerrainSample {
  double z = 0.0;
  Semantic sem = Semantic::kBenchFloor;
  bool drivable = false;  ///< running surface or shoulder
  bool toe_band = false;  ///< within the ignore band of a berm / wall toe
  int road = -1;          ///< road whose profile decided the sample (-1: none)
  double s = 0.0;         ///< station on that road
  double d = 0.0;         ///< lateral offset on that road
  double beyond_edge = 0.0;  ///< distance beyond that road's running-surface edge (< 0 inside)
};

/// Where to start projecting a point onto each road: up to four station indices per road (from
/// the corners of a coarse grid cell; where they disagree the point is near a medial axis and
/// every distinct projection takes part) and the distance to the nearest of them.
struct StationHints {
  static constexpr std::size_t kPerRoad = 4;
  std::vector<std::array<std::size_t, kPerRoad>> station;  ///< per road
  std::vector<std::size_t> count;                          ///< hints used per road
  std::vector<double> dist;                                ///< per road
  void resize(std::size_t roads) {
    station.assign(roads, {});
    count.assign(roads, 0);
    dist.assign(roads, 0.0);
  }
};

class TerrainModel {
 public:
  TerrainModel(const Scenario& scenario, const RoadNetwork& roads, std::uint64_t seed);

  /// Samples the terrain at (x, y) starting from hints (e.g. from station_hints()).
  /// Thread-safe (const).
  [[nodiscard]] TerrainSample sample(double x, double y, const StationHints& hints) const;
  /// Samples at (x, y) with exhaustive hints (slow; for tests and single points).
  [[nodiscard]] TerrainSample sample(double x, double y) const;
  /// Nearest station of every road to (x, y) and the distances (exhaustive, slow).
  void station_hints(double x, double y, StationHints& hints) const;

  /// Discretises the terrain over bounds. Deterministic for any thread count.
  [[nodiscard]] std::unique_ptr<Heightfield> build(const Bounds& bounds, double cell,
                                                   int threads) const;

  [[nodiscard]] const RoadNetwork& roads() const noexcept { return roads_; }

  struct Pothole {
    double x, y, r, depth;
  };
  struct Puddle {
    double x, y, c, s, a, b, level;  ///< centre, heading cos/sin, half-axes, water level
  };
  struct Pile {
    double x, y, r, h, base;
  };
  [[nodiscard]] const std::vector<Pothole>& potholes() const noexcept { return potholes_; }
  [[nodiscard]] const std::vector<Puddle>& puddles() const noexcept { return puddles_; }

 private:
  [[nodiscard]] TerrainSample sample_no_piles(double x, double y, const StationHints& hints) const;
  [[nodiscard]] double pothole_depth(double x, double y) const noexcept;
  [[nodiscard]] const Puddle* puddle_at(double x, double y) const noexcept;
  struct NodeNoise;
  [[nodiscard]] double side_profile(const Road& road, int side, double s, double e, double x,
                                    double y, double z_edge, NodeNoise& noise, Semantic& sem,
                                    bool& toe) const noexcept;

  const Scenario& scenario_;
  const RoadNetwork& roads_;
  std::uint64_t seed_;
  std::vector<Pothole> potholes_;
  std::vector<Puddle> puddles_;
  std::vector<Pile> piles_;
  // Pothole spatial hash: 4 m buckets.
  double hash_x0_ = 0.0, hash_y0_ = 0.0;
  std::size_t hash_w_ = 0, hash_h_ = 0;
  std::vector<std::vector<std::uint32_t>> buckets_;
};

/// Local slope (degrees) of a height field at a node, from central differences over +-2 nodes.
[[nodiscard]] double node_slope_deg(const Heightfield& hf, std::size_t i, std::size_t j);

}  // namespace pitseg::sim
