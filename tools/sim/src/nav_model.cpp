#include "pitseg/sim/nav_model.hpp"

#include <GeographicLib/LocalCartesian.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pitseg/sim/random.hpp"

namespace pitseg::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG = 9.80665;

enum class Fix : std::uint8_t { kFixed, kFloat, kSingle };

// First-order Gauss-Markov process with unit variance.
struct Wander {
  double x = 0.0;
  void step(double a, Rng& rng) { x = a * x + std::sqrt(1.0 - a * a) * rng.normal(); }
};

double window(const NavErrorSpec& e, double t) {
  if (t < e.from_s || t > e.to_s) return 0.0;
  if (e.ramp_s <= 0.0) return 1.0;
  return std::min(smoothstep(e.from_s, e.from_s + e.ramp_s, t),
                  1.0 - smoothstep(e.to_s - e.ramp_s, e.to_s, t));
}
}  // namespace

void utc_to_gps(std::int64_t utc_us, int leap_seconds, std::uint16_t& week, double& tow_s) {
  const std::int64_t gps_us = utc_us + std::int64_t{leap_seconds} * 1'000'000 -
                              drivers::cgi610::kGpsEpochUnixS * 1'000'000;
  const std::int64_t week_us = drivers::cgi610::kSecondsPerWeek * 1'000'000;
  week = static_cast<std::uint16_t>(gps_us / week_us);
  tow_s = static_cast<double>(gps_us % week_us) * 1e-6;
}

Eigen::Vector3d device_euler_deg(const Eigen::Matrix3d& r) {
  double heading = std::atan2(r(0, 1), r(1, 1)) / kDeg;
  if (heading < 0.0) heading += 360.0;
  const double pitch = std::asin(std::clamp(r(2, 1), -1.0, 1.0)) / kDeg;
  const double roll = std::atan2(-r(2, 0), r(2, 2)) / kDeg;
  return {heading, pitch, roll};
}

Eigen::Matrix3d device_rotation(double heading_deg, double pitch_deg, double roll_deg) {
  return (Eigen::AngleAxisd(-heading_deg * kDeg, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

std::vector<NavEpoch> simulate_nav(const NavSpec& spec, const core::Rig& rig,
                                   const PoseTable& truth, std::int64_t start_utc_us,
                                   double duration_s, std::uint64_t seed) {
  namespace c6 = drivers::cgi610;
  std::vector<NavEpoch> out;
  const GeographicLib::LocalCartesian enu(rig.origin.latitude_deg, rig.origin.longitude_deg,
                                          rig.origin.height_m);
  const auto period_us = static_cast<std::int64_t>(std::llround(1e6 / spec.rate_hz));
  // Epochs sit on whole multiples of the period in GPS time.
  const std::int64_t leap_us = std::int64_t{rig.leap_seconds} * 1'000'000;
  const std::int64_t gps0 = start_utc_us + leap_us;
  std::int64_t gps = (gps0 + period_us - 1) / period_us * period_us;
  const auto end_us = start_utc_us + static_cast<std::int64_t>(duration_s * 1e6);
  Rng rng(hash_seed(seed, 0x4A7));
  const double dt = static_cast<double>(period_us) * 1e-6;
  const double a = std::exp(-dt / spec.wander_tau_s);
  std::array<Wander, 6> wander{};  // e, n, u, roll, pitch, heading
  const Eigen::Isometry3d& v_ins = rig.vehicle_from_ins;
  for (; gps - leap_us < end_us; gps += period_us) {
    const std::int64_t utc = gps - leap_us;
    const double t = static_cast<double>(utc - start_utc_us) * 1e-6;
    for (auto& w : wander) w.step(a, rng);
    // Draw every variate every epoch so an injected error never reshuffles the noise.
    std::array<double, 12> n{};
    for (auto& v : n) v = rng.normal();
    Fix fix = Fix::kFixed;
    bool dropout = false;
    Eigen::Vector3d bias_p = Eigen::Vector3d::Zero();
    Eigen::Vector3d bias_a = Eigen::Vector3d::Zero();  // roll, pitch, heading
    for (const NavErrorSpec& e : spec.errors) {
      const bool on = t >= e.from_s && t <= e.to_s;
      double v = 0.0;
      switch (e.kind) {
        case NavErrorKind::kFloat:
          if (on && fix == Fix::kFixed) fix = Fix::kFloat;
          break;
        case NavErrorKind::kSingle:
          if (on) fix = Fix::kSingle;
          break;
        case NavErrorKind::kDropout:
          if (on) dropout = true;
          break;
        case NavErrorKind::kBias: v = e.value * window(e, t); break;
        case NavErrorKind::kDrift: v = on ? e.value * (t - e.from_s) : 0.0; break;
      }
      switch (e.axis) {
        case NavAxis::kX: bias_p.x() += v; break;
        case NavAxis::kY: bias_p.y() += v; break;
        case NavAxis::kZ: bias_p.z() += v; break;
        case NavAxis::kRoll: bias_a.x() += v; break;
        case NavAxis::kPitch: bias_a.y() += v; break;
        case NavAxis::kYaw: bias_a.z() += v; break;
        case NavAxis::kNone: break;
      }
    }
    if (dropout) continue;
    double s_xy = spec.xy_sigma_m;
    double s_z = spec.z_sigma_m;
    double s_att = spec.att_sigma_deg;
    double s_yaw = spec.yaw_sigma_deg;
    std::uint8_t status = 0x42;  // RTK fixed with heading, integrated
    int sats = 28;
    double age = 1.0;
    if (fix == Fix::kFloat) {
      s_xy = spec.float_sigma_m;
      s_z = 1.5 * spec.float_sigma_m;
      s_att *= 2.0;
      s_yaw *= 3.0;
      status = 0x52;
      sats = 17;
      age = 4.0;
    } else if (fix == Fix::kSingle) {
      s_xy = spec.single_sigma_m;
      s_z = 1.6 * spec.single_sigma_m;
      s_att *= 3.0;
      s_yaw *= 6.0;
      status = 0x12;
      sats = 11;
      age = 0.0;
    }
    // Mostly a slow wander, plus a little white noise; degraded fixes wander (the INS filter
    // smooths them) rather than jump about.
    const double white = fix == Fix::kFixed ? 0.6 : 0.1;
    const double slow = std::sqrt(1.0 - white * white);
    const Eigen::Vector3d pe(s_xy * (slow * wander[0].x + white * n[0]),
                             s_xy * (slow * wander[1].x + white * n[1]),
                             s_z * (slow * wander[2].x + white * n[2]));
    const Eigen::Vector3d ae(s_att * (0.8 * wander[3].x + 0.6 * n[3]),
                             s_att * (0.8 * wander[4].x + 0.6 * n[4]),
                             s_yaw * (0.8 * wander[5].x + 0.6 * n[5]));
    NavEpoch ep;
    ep.t = t;
    ep.pos_error = pe + bias_p;
    ep.att_error = ae + bias_a;

    const Eigen::Isometry3d wv = truth.at(t);
    const Eigen::Isometry3d wi = wv * v_ins;
    const Eigen::Vector3d p = wi.translation() + ep.pos_error;
    const Eigen::Vector3d eul = device_euler_deg(wi.linear());
    c6::NavSample& s = ep.sample;
    utc_to_gps(utc, rig.leap_seconds, s.gps_week, s.gps_tow_s);
    s.utc_us = utc;
    s.leap_seconds = rig.leap_seconds;
    s.arrival_ns = (utc + static_cast<std::int64_t>(spec.serial_latency_s * 1e6)) * 1000;
    double lat = 0.0;
    double lon = 0.0;
    double h = 0.0;
    enu.Reverse(p.x(), p.y(), p.z(), lat, lon, h);
    s.latitude_deg = lat;
    s.longitude_deg = lon;
    s.height_m = rig.altitude_datum == core::AltitudeDatum::kMsl ? h - rig.geoid_separation_m : h;
    double heading = eul.x() + ep.att_error.z();
    heading = std::fmod(heading + 360.0, 360.0);
    s.heading_deg = heading;
    s.pitch_deg = eul.y() + ep.att_error.y();
    s.roll_deg = eul.z() + ep.att_error.x();
    // Velocity of the INS point, and the IMU's rates and specific force in the device frame,
    // averaged over the output interval as the unit's strapdown integration does.
    const auto ins_at = [&](double tt) -> Eigen::Vector3d { return (truth.at(tt) * v_ins).translation(); };
    const double hdt = 0.5 * dt;
    const Eigen::Vector3d v_ins_w = (ins_at(t + hdt) - ins_at(t - hdt)) / dt;
    const Eigen::Vector3d a_ins_w = (ins_at(t + dt) - 2.0 * ins_at(t) + ins_at(t - dt)) / (dt * dt);
    const double vs = fix == Fix::kFixed ? 0.01 : (fix == Fix::kFloat ? 0.05 : 0.15);
    s.velocity_enu = v_ins_w + Eigen::Vector3d(vs * n[6], vs * n[7], vs * n[8]);
    s.speed_mps = std::hypot(s.velocity_enu.x(), s.velocity_enu.y());
    const Eigen::AngleAxisd turn(truth.at(t - hdt).linear().transpose() * truth.at(t + hdt).linear());
    const Eigen::Vector3d w_body = turn.axis() * turn.angle() / dt;  // vehicle frame, rad/s
    const Eigen::Matrix3d r_vi = v_ins.linear();
    s.gyro_dps = r_vi.transpose() * w_body / kDeg + Eigen::Vector3d::Constant(spec.gyro_sigma_dps * n[9]);
    const Eigen::Vector3d f_w = a_ins_w + Eigen::Vector3d(0.0, 0.0, kG);
    s.accel_g = wi.linear().transpose() * f_w / kG +
                Eigen::Vector3d(spec.acc_sigma_g * n[10], spec.acc_sigma_g * n[11], spec.acc_sigma_g * n[9]);
    s.vehicle_rate_dps = w_body / kDeg;
    s.vehicle_accel_g = wv.linear().transpose() * a_ins_w / kG;
    s.sigma_position_enu_m = Eigen::Vector3d(s_xy, s_xy, s_z);
    s.sigma_velocity_enu_mps = Eigen::Vector3d::Constant(vs);
    s.sigma_speed_mps = vs;
    s.sigma_heading_deg = s_yaw;
    s.sigma_pitch_deg = s_att;
    s.sigma_roll_deg = s_att;
    s.satellites_used = {static_cast<std::uint8_t>(sats), static_cast<std::uint8_t>(sats - 2)};
    s.satellites_tracked = {static_cast<std::uint8_t>(sats + 9), static_cast<std::uint8_t>(sats + 6)};
    s.age_s = age;
    s.warnings = c6::kWarnNoOdometer;  // no wheel-speed input connected: normal (spec §3.2)
    s.quality = c6::classify_status(status);
    s.track_deg = std::fmod(std::atan2(s.velocity_enu.x(), s.velocity_enu.y()) / kDeg + 360.0, 360.0);
    s.source = c6::NavSource::kGpchc;
    c6::NavFields& has = s.has;
    has.time = has.status = has.position = has.height = has.velocity = has.speed = true;
    has.heading = has.pitch_roll = has.gyro = has.accel = true;
    has.vehicle_rates = has.vehicle_accel = true;
    has.sigma_position = has.sigma_velocity = has.sigma_attitude = true;
    has.satellites = has.satellites_tracked = has.age = has.warnings = has.track = true;
    (void)c6::check_plausible(s);
    out.push_back(ep);
  }
  return out;
}

}  // namespace pitseg::sim
