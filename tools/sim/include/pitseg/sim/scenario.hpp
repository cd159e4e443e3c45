#pragma once
/// @file
/// A simulator scenario: the mine (roads, berms, walls, piles, puddles, objects), the two drives
/// (survey and live), the lidar and the navigation model. One struct per concept with in-class
/// defaults; the YAML (config/scenarios/*.yaml, docs/simulator.md) overrides field by field.
/// Frames: local ENU at the rig's origin, metres; headings are ENU yaw in degrees,
/// counter-clockwise from east (+x). Lateral offsets are positive to the left of the road's
/// direction of travel (increasing station).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pitseg::sim {

/// One piece of a road centreline.
struct SegmentSpec {
  double length_m = 100.0;  ///< along the centreline
  double radius_m = 0.0;    ///< 0 = straight; > 0 curves left, < 0 curves right (|r| >= 20 m)
  double grade_pct = 0.0;   ///< longitudinal grade, + climbs in the direction of travel
};

/// Where a road branches off an earlier road (a T or Y intersection).
struct BranchSpec {
  std::string road;        ///< parent road id (defined earlier in the file)
  double at_m = 0.0;       ///< station on the parent where this road's centreline starts
  double angle_deg = 90.0; ///< heading relative to the parent's, + = to the left
};

/// A safety berm (windrow) along one road edge.
struct BermSpec {
  double height_m = 1.6;       ///< 0 = no berm
  double height_jitter = 0.12; ///< relative variation of the height along the road (0..0.5)
  double slope_deg = 36.0;     ///< angle of both flanks
  double crest_m = 0.5;        ///< flat-ish top width
};

/// What lies beyond a berm.
enum class Beyond : std::uint8_t {
  kFlat,  ///< bench floor at road level
  kWall,  ///< faces going up (cut side)
  kDrop,  ///< faces going down (fill / bench edge side)
};

/// One side of a road, from the road edge outwards.
struct SideSpec {
  double shoulder_m = 0.6;      ///< flat spill strip between road edge and berm toe
  BermSpec berm;
  Beyond beyond = Beyond::kFlat;
  double setback_m = 3.0;       ///< flat ground between the berm's back toe and the first face
  double face_height_m = 12.0;  ///< height of each face (wall up / drop down)
  double face_deg = 70.0;       ///< face angle from horizontal
  double bench_width_m = 10.0;  ///< bench floor between faces
  int benches = 2;              ///< number of faces
  double face_roughness_m = 0.3;  ///< irregularity of the faces (horizontal, metres)
  /// Absolute elevation of the last bench (drop: its floor, wall: its top). When set, the faces
  /// span road level to this level in as few benches of at most face_height_m as possible
  /// (a ramp climbing out of the pit floor); otherwise benches x face_height_m relative to the
  /// road.
  std::optional<double> level_m;
};

/// Road surface condition.
struct SurfaceSpec {
  double undulation_m = 0.08;             ///< amplitude of metre-scale undulation
  double undulation_wavelength_m = 8.0;   ///< its dominant wavelength
  double rut_depth_m = 0.04;              ///< wheel-track ruts
  double rut_width_m = 0.9;               ///< width of one rut
  double rut_spacing_m = 4.0;             ///< distance between a lane's two wheel tracks
  double pothole_density = 0.25;          ///< potholes per 100 m² of road
  double pothole_radius_min_m = 0.2;
  double pothole_radius_max_m = 0.6;
  double pothole_depth_m = 0.10;          ///< mean depth
  double washboard_amplitude_m = 0.015;   ///< corrugation amplitude (half peak-to-peak)
  double washboard_wavelength_m = 0.8;
  double washboard_fraction = 0.3;        ///< share of the road length with corrugations
  double roughness_m = 0.008;             ///< gravel micro-roughness (per 0.1 m cell)
  double puddle_density = 0.0;            ///< random puddles per 1000 m² of road
  double reflectivity = 0.22;             ///< mean 905 nm reflectivity of the running surface
};

/// A haul road.
struct RoadSpec {
  std::string id;
  std::array<double, 2> start_xy{0.0, 0.0};  ///< centreline start (ignored with branch)
  double heading_deg = 0.0;                   ///< initial heading (ignored with branch)
  double elevation_m = 0.0;                   ///< start elevation (ignored with branch)
  std::optional<BranchSpec> branch;
  double width_m = 20.0;          ///< running surface width, edge to edge (12..40)
  double crossfall_pct = 2.0;     ///< one-way cross slope, + = right side lower
  double crown_pct = 0.0;         ///< two-way slope down from the centreline
  double edge_wander_m = 1.0;     ///< amplitude of the irregular edges (0..3)
  double flare_m = 8.0;           ///< extra half-width at a branch's mouth (rounded corners)
  double flare_length_m = 20.0;   ///< length over which the flare fades out
  std::vector<double> lanes_m;    ///< lane centre offsets for ruts; empty = ±width/4
  std::vector<SegmentSpec> segments;
  SideSpec left;
  SideSpec right;
  SurfaceSpec surface;
};

/// A puddle: flat water in a shallow depression on a road; returns nothing.
struct PuddleSpec {
  std::string road;
  double at_m = 0.0;      ///< station
  double offset_m = 0.0;  ///< lateral offset of the centre
  double length_m = 4.0;  ///< along the road
  double width_m = 2.0;   ///< across the road
};

/// A spoil pile (cone at the angle of repose with a rounded top).
struct PileSpec {
  std::array<double, 2> at_xy{0.0, 0.0};
  double radius_m = 10.0;  ///< base radius
  double height_m = 5.0;
};

enum class ObjectType : std::uint8_t {
  kHaulTruckLarge,  ///< ~13 m long ultra-class haul truck
  kHaulTruckSmall,  ///< ~7 m long rigid dump truck
  kShovel,          ///< hydraulic / rope power shovel
  kPickup,          ///< light vehicle with a buggy whip
  kCone,
  kBarrier,         ///< 3 m jersey barrier
  kRock,
  kPerson,
};

/// One object, or a row / random scatter of them.
struct ObjectSpec {
  ObjectType type = ObjectType::kRock;
  std::string road;          ///< place on this road's frame (else at_xy)
  double at_m = 0.0;         ///< station on the road
  double offset_m = 0.0;     ///< lateral offset on the road
  std::optional<std::array<double, 2>> at_xy;  ///< absolute ENU position (instead of road)
  double heading_deg = 0.0;  ///< relative to the road direction (absolute ENU with at_xy)
  double speed_mps = 0.0;    ///< > 0: moves forward (along the road, or straight with at_xy)
  double size_m = 0.0;       ///< rocks: largest dimension; 0 = random in size range
  std::array<double, 2> size_range_m{0.2, 1.5};  ///< rocks: random size range
  int count = 1;             ///< copies
  double spacing_m = 5.0;    ///< along the road between copies (count > 1, not scattered)
  bool scatter = false;      ///< random positions on the road between at_m and to_m
  double to_m = 0.0;         ///< scatter: end station
  bool in_survey = false;    ///< present during the survey drive too
};

/// Vehicle body motion.
struct ShakeSpec {
  double roll_deg = 0.6;       ///< amplitude of low-frequency roll
  double pitch_deg = 0.5;      ///< amplitude of low-frequency pitch
  double freq_min_hz = 0.5;    ///< roll / pitch frequencies lie in this band
  double freq_max_hz = 1.5;
  double bounce_m = 0.03;      ///< amplitude of vertical bounce
  double bounce_min_hz = 1.0;
  double bounce_max_hz = 2.0;
  double jitter_deg = 0.04;    ///< high-frequency angular jitter (engine, gravel)
  double jitter_hz = 12.0;     ///< centre of the jitter band
  double suspension_hz = 1.6;  ///< natural frequency of the wheel-to-body suspension
  double suspension_damping = 0.3;  ///< damping ratio
};

/// The vehicle's geometry (for terrain following).
struct VehicleSpec {
  double wheelbase_m = 4.6;
  double track_m = 2.8;
  double tyre_footprint_m = 0.5;  ///< contact patch length (smooths small bumps)
};

/// One leg of a route: a road, from one station to another (backwards when from > to).
struct RouteLeg {
  std::string road;
  double from_m = 0.0;
  double to_m = -1.0;  ///< -1 = the road's end
};

/// Injected navigation error, active from from_s to to_s (seconds since the run start).
enum class NavErrorKind : std::uint8_t {
  kBias,     ///< constant offset of one axis (value)
  kDrift,    ///< offset growing at rate per second from from_s (value = rate)
  kFloat,    ///< RTK float: decimetre noise and wander
  kSingle,   ///< single point: metre noise and wander, no RTK
  kDropout,  ///< no nav output at all
};
enum class NavAxis : std::uint8_t { kNone, kX, kY, kZ, kRoll, kPitch, kYaw };

struct NavErrorSpec {
  NavErrorKind kind = NavErrorKind::kBias;
  NavAxis axis = NavAxis::kNone;  ///< bias / drift: x, y, z (m), roll, pitch, yaw (deg)
  double value = 0.0;             ///< bias: offset; drift: offset per second
  double from_s = 0.0;
  double to_s = 1e9;
  double ramp_s = 1.0;            ///< bias fades in / out over this time
};

/// The CGI-610 model (truth -> noisy INS output).
struct NavSpec {
  double rate_hz = 20.0;
  double xy_sigma_m = 0.012;        ///< RTK fixed horizontal noise
  double z_sigma_m = 0.02;          ///< RTK fixed vertical noise
  double att_sigma_deg = 0.03;      ///< roll / pitch noise
  double yaw_sigma_deg = 0.05;      ///< heading noise
  double wander_tau_s = 20.0;       ///< correlation time of the slowly wandering part
  double float_sigma_m = 0.25;      ///< RTK float position error (wander + noise)
  double single_sigma_m = 1.5;      ///< single point position error
  double gyro_sigma_dps = 0.05;
  double acc_sigma_g = 0.002;
  double serial_latency_s = 0.02;   ///< capture time of a sentence after its epoch
  double can_latency_s = 0.004;
  bool write_can = true;            ///< also write nav.candump.log
  std::vector<NavErrorSpec> errors;
};

/// One drive: route, speed and body motion.
struct DriveSpec {
  std::vector<RouteLeg> route;
  double lane_offset_m = -5.0;     ///< + left of the road's direction of travel
  double speed_kmh = 30.0;         ///< cruise speed (slower in tight curves)
  double max_lateral_accel = 1.5;  ///< m/s², limits curve speed
  double accel = 0.6;              ///< m/s², speeding up / slowing down
  double start_speed_kmh = -1.0;   ///< -1 = start at cruise speed
  ShakeSpec shake;
  VehicleSpec vehicle;
  NavSpec nav;
};

/// The RS-M1 model.
struct LidarSpec {
  std::array<double, 5> zone_azimuth_deg{-48.0, -24.0, 0.0, 24.0, 48.0};  ///< zone centres
  std::array<double, 5> zone_elevation_deg{-5.4, 0.0, 5.4, 0.0, -5.4};    ///< zone tilts
  double zone_width_deg = 24.0;        ///< horizontal span of one zone
  double zone_height_deg = 25.0;       ///< vertical span of one zone
  double scan_curvature_deg = 0.6;     ///< rows bend by this much at the zone edges
  double mems_nonlinearity = 0.9;      ///< 0 = uniform columns; > 0 denser at the zone edges
  double range_sigma_m = 0.025;        ///< range noise at short range
  double range_sigma_per_100m = 0.02;  ///< extra noise per 100 m
  double max_range_10pct_m = 180.0;    ///< detection range at 10 % reflectivity, normal incidence
  double max_range_m = 200.0;          ///< hardware limit
  double min_range_m = 0.2;
  double dropout = 0.002;              ///< random loss of any return
  double temperature_c = 38.0;         ///< MEMS temperature at the start
  double temperature_drift_c_per_min = 0.5;
  double dust_density = 0.0;           ///< dust returns per metre of ray (0 = clear air)
  double dust_max_range_m = 12.0;      ///< dust returns only this close
};

/// World discretisation.
struct WorldSpec {
  double cell_m = 0.1;            ///< height-field cell (0.05..0.5)
  double view_margin_m = 200.0;   ///< terrain kept this far around the drives
  double ground_slope_deg = 15.0; ///< off-road flat terrain steeper than this is non-ground
  double toe_band_m = 0.25;       ///< half-width of the ignore band at berm / wall toes
  double truth_raster_m = 0.5;    ///< cell of the survey's top-down truth raster
  double terrain_undulation_m = 0.15;  ///< off-road ground undulation
};

struct Scenario {
  std::string name = "unnamed";
  std::uint64_t seed = 1;                 ///< master seed (--seed overrides)
  std::string start_utc = "2024-05-14T02:00:00Z";
  std::int64_t start_utc_us = 1'715'652'000'000'000;  ///< parsed from start_utc
  double duration_s = 30.0;               ///< live drive (--duration overrides)
  double survey_duration_s = -1.0;        ///< -1 = same as the live drive
  WorldSpec world;
  std::vector<RoadSpec> roads;
  std::vector<PuddleSpec> puddles;
  std::vector<PileSpec> piles;
  std::vector<ObjectSpec> objects;
  DriveSpec live;
  DriveSpec survey;  ///< fields not given default to live's; nav.errors default to none
  LidarSpec lidar;
};

/// Loads a scenario file. Throws std::runtime_error("<file>:<line>: <field>: <problem>") for a
/// bad value or an unknown field, and lists every cross-reference problem at once.
[[nodiscard]] Scenario load_scenario(const std::string& path);
/// Same from YAML text (name used in messages).
[[nodiscard]] Scenario parse_scenario(const std::string& yaml_text, const std::string& name);
/// Cross-field checks (unknown road ids, empty route, ...); empty when fine.
[[nodiscard]] std::vector<std::string> validate(const Scenario& s);

/// "2024-05-14T02:00:00Z" (fraction optional) -> µs since the Unix epoch; nullopt if malformed.
[[nodiscard]] std::optional<std::int64_t> parse_utc(const std::string& text);

[[nodiscard]] const char* to_string(ObjectType t) noexcept;

}  // namespace pitseg::sim
