#pragma once
/// @file
/// Ground-truth files of a simulated run (docs/formats.md, docs/simulator.md): NNNNNN.label and
/// NNNNNN.sem per frame, frames.csv, semantics.csv, poses.csv (true vehicle pose, 200 Hz),
/// nav_errors.csv, and for the survey road_boundary.csv (berm / wall toes).

#include <string>
#include <vector>

#include "pitseg/sim/frame_generator.hpp"
#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/nav_model.hpp"
#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/vehicle_motion.hpp"

namespace pitseg::sim {

class TruthWriter {
 public:
  explicit TruthWriter(std::string dir);
  /// Writes the frame's label and semantic files and keeps its frames.csv row.
  void write_frame(const FrameData& frame);
  void write_frames_csv() const;
  void write_semantics_csv() const;
  /// utc_us,x,y,z,qw,qx,qy,qz at 200 Hz over [0, duration].
  void write_poses(const PoseTable& poses, std::int64_t start_utc_us, double duration_s) const;
  /// utc_us,status,de_m,dn_m,du_m,droll_deg,dpitch_deg,dheading_deg for every nav epoch written.
  void write_nav_errors(const std::vector<NavEpoch>& epochs) const;

 private:
  struct Row {
    std::size_t frame;
    std::int64_t stamp;
    std::size_t points;
    std::uint32_t valid;
  };
  std::string dir_;
  std::vector<Row> rows_;
};

/// Road edges as polylines of the toes where the drivable surface ends (berm toe or the outer
/// edge of the shoulder), sampled every metre, broken where another road crosses (berm gaps):
/// road,side,piece,x,y,z.
void write_road_boundaries(const RoadNetwork& roads, const Heightfield& terrain,
                           const std::string& path);

/// "000042"
[[nodiscard]] std::string frame_name(std::size_t frame);

}  // namespace pitseg::sim
