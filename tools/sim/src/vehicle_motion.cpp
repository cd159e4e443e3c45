#include "pitseg/sim/vehicle_motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "pitseg/core/rig.hpp"
#include "pitseg/sim/random.hpp"

namespace pitseg::sim {

namespace {
constexpr double kRate = 1000.0;  // Hz
constexpr double kDeg = std::numbers::pi / 180.0;

// A sum of sinusoids with random frequencies in a band: a band-limited, smooth shake signal
// whose peaks reach about the amplitude and never exceed 1.5 times it.
struct Shake {
  std::array<double, 5> f{}, ph{}, a{};
  int n = 0;
  Shake(Rng& rng, double amp, double fmin, double fmax, int count) : n(count) {
    for (int k = 0; k < n; ++k) {
      const auto u = static_cast<std::size_t>(k);
      f[u] = rng.uniform(fmin, fmax);
      ph[u] = rng.uniform(0.0, 2.0 * std::numbers::pi);
      a[u] = amp * rng.uniform(0.6, 1.0) * 1.5 / static_cast<double>(n);
    }
  }
  [[nodiscard]] double operator()(double t) const {
    double v = 0.0;
    for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
      v += a[k] * std::sin(2.0 * std::numbers::pi * f[k] * t + ph[k]);
    }
    return v;
  }
};

double footprint_height(const Heightfield& hf, double x, double y, double c, double s, double fp) {
  return (hf.height(x - 0.5 * fp * c, y - 0.5 * fp * s) + hf.height(x, y) +
          hf.height(x + 0.5 * fp * c, y + 0.5 * fp * s)) /
         3.0;
}
}  // namespace

PoseTable::PoseTable(double t0, double dt, std::vector<Eigen::Vector3d> pos,
                     std::vector<Eigen::Quaterniond> rot)
    : t0_(t0), dt_(dt), pos_(std::move(pos)), rot_(std::move(rot)) {}

Eigen::Isometry3d PoseTable::at(double t) const noexcept {
  const double u = std::clamp((t - t0_) / dt_, 0.0, static_cast<double>(pos_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(u), pos_.size() - 2);
  const double a = u - static_cast<double>(i);
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = rot_[i].slerp(a, rot_[i + 1]).toRotationMatrix();
  p.translation() = pos_[i] + (pos_[i + 1] - pos_[i]) * a;
  return p;
}

Eigen::Vector3d PoseTable::velocity(double t) const noexcept {
  const double h = 0.01;
  return (at(t + h).translation() - at(t - h).translation()) / (2.0 * h);
}

Eigen::Vector3d PoseTable::acceleration(double t) const noexcept {
  const double h = 0.02;
  return (at(t + h).translation() - 2.0 * at(t).translation() + at(t - h).translation()) / (h * h);
}

Eigen::Vector3d PoseTable::angular_velocity(double t) const noexcept {
  const double h = 0.005;
  const Eigen::Matrix3d r0 = at(t - h).linear();
  const Eigen::Matrix3d r1 = at(t + h).linear();
  const Eigen::AngleAxisd aa(r0.transpose() * r1);
  return aa.axis() * aa.angle() / (2.0 * h);
}

Eigen::Matrix3d rotation_on_slope(double yaw, double gx, double gy) {
  const Eigen::Vector3d n = Eigen::Vector3d(-gx, -gy, 1.0).normalized();
  Eigen::Vector3d x = Eigen::Vector3d(1.0, 0.0, gx);
  x = (x - n * n.dot(x)).normalized();
  const Eigen::Vector3d y = n.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = n;
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * r;
}

void rest_on_terrain(const Heightfield& terrain, double x, double y, double yaw, double wheelbase,
                     double track, bool rear_origin, Eigen::Matrix3d& rot, double& z) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  const double xr = rear_origin ? 0.0 : -wheelbase / 2.0;
  const double xf = xr + wheelbase;
  auto h = [&](double u, double v) { return terrain.height(x + u * c - v * s, y + u * s + v * c); };
  const double fl = h(xf, track / 2.0);
  const double fr = h(xf, -track / 2.0);
  const double rl = h(xr, track / 2.0);
  const double rr = h(xr, -track / 2.0);
  const double gx = ((fl + fr) - (rl + rr)) / (2.0 * wheelbase);
  const double gy = ((fl + rl) - (fr + rr)) / (2.0 * track);
  rot = rotation_on_slope(yaw, gx, gy);
  z = rear_origin ? 0.5 * (rl + rr) : 0.25 * (fl + fr + rl + rr);
}

PoseTable simulate_drive(const DriveSpec& drive, const Path& path, const Heightfield& terrain,
                         double duration_s, std::uint64_t seed, double lead_s, double tail_s) {
  const double cruise = drive.speed_kmh / 3.6;
  const double start = drive.start_speed_kmh < 0.0 ? cruise : drive.start_speed_kmh / 3.6;
  const std::vector<double> profile =
      path.speed_profile(cruise, start, drive.max_lateral_accel, drive.accel);
  auto speed_at = [&](double s) {
    const double u = std::clamp(s / Path::kStep, 0.0, static_cast<double>(profile.size() - 1));
    const auto i = std::min(static_cast<std::size_t>(u), profile.size() - 2);
    const double a = u - static_cast<double>(i);
    return profile[i] + (profile[i + 1] - profile[i]) * a;
  };
  Rng rng(hash_seed(seed, 0xD41E));
  const ShakeSpec& sh = drive.shake;
  const Shake roll(rng, sh.roll_deg * kDeg, sh.freq_min_hz, sh.freq_max_hz, 3);
  const Shake pitch(rng, sh.pitch_deg * kDeg, sh.freq_min_hz, sh.freq_max_hz, 3);
  const Shake bounce(rng, sh.bounce_m, sh.bounce_min_hz, sh.bounce_max_hz, 3);
  const Shake jit_r(rng, sh.jitter_deg * kDeg, 0.6 * sh.jitter_hz, 1.4 * sh.jitter_hz, 5);
  const Shake jit_p(rng, sh.jitter_deg * kDeg, 0.6 * sh.jitter_hz, 1.4 * sh.jitter_hz, 5);
  const VehicleSpec& veh = drive.vehicle;
  const double w = 2.0 * std::numbers::pi * sh.suspension_hz;
  const double zeta = sh.suspension_damping;
  const double dt = 1.0 / kRate;
  const double t_begin = -lead_s;
  const auto steps = static_cast<std::size_t>(std::ceil((duration_s + lead_s + tail_s) * kRate)) + 1;

  std::vector<Eigen::Vector3d> pos(steps);
  std::vector<Eigen::Quaterniond> rot(steps);
  double s = 0.0;
  // Corner order: front-left, front-right, rear-left, rear-right.
  std::array<double, 4> zc{}, vc{}, zw_prev{};
  bool first = true;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = t_begin + static_cast<double>(k) * dt;
    double x = 0.0;
    double y = 0.0;
    double yaw = 0.0;
    path.at(s, x, y, yaw);
    const double v = speed_at(s + Path::kStep);
    const double c = std::cos(yaw);
    const double sn = std::sin(yaw);
    const std::array<double, 4> cu{veh.wheelbase_m, veh.wheelbase_m, 0.0, 0.0};
    const std::array<double, 4> cv{veh.track_m / 2, -veh.track_m / 2, veh.track_m / 2, -veh.track_m / 2};
    std::array<double, 4> zw{};
    for (std::size_t q = 0; q < 4; ++q) {
      zw[q] = footprint_height(terrain, x + cu[q] * c - cv[q] * sn, y + cu[q] * sn + cv[q] * c, c,
                               sn, veh.tyre_footprint_m);
    }
    if (first) {
      zc = zw;
      zw_prev = zw;
      first = false;
    }
    for (std::size_t q = 0; q < 4; ++q) {
      // Quarter car: spring on the relative height, damper on the relative velocity.
      const double vw = (zw[q] - zw_prev[q]) / dt;
      const double acc = w * w * (zw[q] - zc[q]) + 2.0 * zeta * w * (vw - vc[q]);
      vc[q] += acc * dt;
      zc[q] += vc[q] * dt;
    }
    zw_prev = zw;
    const double gx = ((zc[0] + zc[1]) - (zc[2] + zc[3])) / (2.0 * veh.wheelbase_m);
    const double gy = ((zc[0] + zc[2]) - (zc[1] + zc[3])) / (2.0 * veh.track_m);
    const double z = 0.5 * (zc[2] + zc[3]);
    // Shake grows with speed (a parked truck does not rock).
    const double g = smoothstep(0.0, 5.0, v);
    const Eigen::Matrix3d body = core::rotation_from_rpy_deg(
        (roll(t) + jit_r(t)) * g / kDeg, (pitch(t) + jit_p(t)) * g / kDeg, 0.0);
    const Eigen::Matrix3d r = rotation_on_slope(yaw, gx, gy) * body;
    pos[k] = Eigen::Vector3d(x, y, z + bounce(t) * g);
    rot[k] = Eigen::Quaterniond(r).normalized();
    s = std::min(path.length(), s + v * dt);
  }
  return PoseTable(t_begin, dt, std::move(pos), std::move(rot));
}

}  // namespace pitseg::sim
