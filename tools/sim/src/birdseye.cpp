#include "pitseg/sim/birdseye.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pitseg::sim {

namespace {
cv::Vec3b semantic_colour(Semantic s) {  // BGR
  switch (s) {
    case Semantic::kRoad: return {150, 150, 150};
    case Semantic::kShoulder: return {120, 140, 150};
    case Semantic::kBenchFloor: return {90, 120, 140};
    case Semantic::kPuddle: return {200, 120, 40};
    case Semantic::kBerm: return {40, 100, 170};
    case Semantic::kWall: return {60, 70, 110};
    case Semantic::kPile: return {50, 130, 190};
    case Semantic::kHaulTruck: return {0, 220, 255};
    case Semantic::kShovel: return {0, 160, 255};
    case Semantic::kLightVehicle: return {255, 255, 255};
    case Semantic::kCone: return {0, 100, 255};
    case Semantic::kBarrier: return {220, 220, 220};
    case Semantic::kRock: return {80, 80, 200};
    case Semantic::kPerson: return {255, 0, 255};
    default: return {0, 0, 0};
  }
}
}  // namespace

void write_birdseye(const Simulator& sim, RunKind kind, std::size_t frame, const std::string& png,
                    double half_extent, double px) {
  FrameData fd;
  sim.generate_frame(kind, frame, fd);
  const double t = static_cast<double>(frame) * 0.1;
  const Eigen::Vector3d c = sim.poses(kind).at(t).translation();
  const int n = static_cast<int>(2.0 * half_extent / px);
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(0, 0, 0));
  FrameObjects fo;
  sim.objects().prepare(t, t, kind == RunKind::kSurvey, fo);
  const Heightfield& hf = sim.terrain();
  const double top = hf.max_height() + 50.0;
  const double down[3] = {0.0, 0.0, -1.0};
  for (int r = 0; r < n; ++r) {
    for (int q = 0; q < n; ++q) {
      const double x = c.x() - half_extent + (q + 0.5) * px;
      const double y = c.y() + half_extent - (r + 0.5) * px;
      if (!hf.contains(x, y)) continue;
      const double o[3] = {x, y, top};
      WorldHit hit;
      if (!sim.world().cast(fo, o, down, 0.0, 1e4, t, hit)) continue;
      // Lambert shading from the north-west, so berms and faces stand out.
      const double shade = std::clamp(0.55 + 0.45 * (-0.5 * hit.nx + 0.5 * hit.ny + 0.7 * hit.nz), 0.2, 1.0);
      const cv::Vec3b col = semantic_colour(hit.semantic);
      img.at<cv::Vec3b>(r, q) = cv::Vec3b(static_cast<std::uint8_t>(col[0] * shade),
                                          static_cast<std::uint8_t>(col[1] * shade),
                                          static_cast<std::uint8_t>(col[2] * shade));
    }
  }
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::uint8_t> valid;
  sim.points_in_map(kind, fd, pts, valid);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (valid[i] == 0) continue;
    const int q = static_cast<int>((pts[i].x() - (c.x() - half_extent)) / px);
    const int r = static_cast<int>(((c.y() + half_extent) - pts[i].y()) / px);
    if (q < 0 || r < 0 || q >= n || r >= n) continue;
    const int cls = fd.labels[i] & 0x03;
    const cv::Vec3b col = cls == 1 ? cv::Vec3b(60, 230, 60) : (cls == 2 ? cv::Vec3b(40, 40, 255) : cv::Vec3b(0, 255, 255));
    img.at<cv::Vec3b>(r, q) = col;
  }
  const int vq = n / 2;
  cv::circle(img, cv::Point(vq, vq), 6, cv::Scalar(255, 255, 0), 2);
  cv::putText(img, sim.scenario().name + " " + to_string(kind) + " frame " + std::to_string(frame),
              cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 2);
  if (!cv::imwrite(png, img)) throw std::runtime_error(png + ": cannot write PNG");
}

}  // namespace pitseg::sim
