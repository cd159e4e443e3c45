# narrow_curves: a narrow one-lane access road winding up a pit wall: tight alternating curves
# (35-60 m radius), 6-8 % grade, 3 % crossfall, a bad surface (deep ruts, many potholes,
# corrugations) and strong body shake. Wall on the left, a drop behind a low berm on the right.
# Rockfall on the road, a parked pickup in a widening, a person walking up, cones, light dust.
# Every field is documented in docs/simulator.md; fields left out keep their defaults.
# Frame: local ENU at the rig's origin; headings counter-clockwise from east; lateral offsets
# + to the left of the road's direction of travel.

name: narrow_curves
seed: 3
start_utc: "2024-05-14T05:10:00Z"
duration_s: 30

world:
  cell_m: 0.1
  view_margin_m: 200
  ground_slope_deg: 15
  toe_band_m: 0.25

roads:
  - id: access
    start_xy: [0, 0]
    heading_deg: 30
    elevation_m: -40
    width_m: 12                  # one lane
    crossfall_pct: 3.0           # towards the wall side ditch... here: + = right side lower
    edge_wander_m: 1.6
    lanes_m: [0.0]               # one lane of ruts, in the middle
    segments:
      - {length_m: 40, radius_m: 0, grade_pct: 6}
      - {length_m: 55, radius_m: 35, grade_pct: 7}     # left
      - {length_m: 25, radius_m: 0, grade_pct: 8}
      - {length_m: 70, radius_m: -45, grade_pct: 8}    # right
      - {length_m: 20, radius_m: 0, grade_pct: 6}
      - {length_m: 80, radius_m: 60, grade_pct: 7}     # left
      - {length_m: 60, radius_m: -40, grade_pct: 8}    # right
      - {length_m: 50, radius_m: 0, grade_pct: 6}
      - {length_m: 90, radius_m: 50, grade_pct: 7}
    left:                        # cut: wall going up
      shoulder_m: 0.4
      berm: {height_m: 1.2, height_jitter: 0.2, slope_deg: 38, crest_m: 0.3}
      beyond: wall
      setback_m: 1.5
      face_height_m: 10
      face_deg: 74
      bench_width_m: 6
      benches: 3
      face_roughness_m: 0.5
    right:                       # fill: a drop behind the berm
      shoulder_m: 0.3
      berm: {height_m: 2.0, height_jitter: 0.15, slope_deg: 40, crest_m: 0.4}
      beyond: drop
      setback_m: 0.8
      face_height_m: 10
      face_deg: 62
      bench_width_m: 8
      benches: 3
    surface:
      undulation_m: 0.15
      undulation_wavelength_m: 6
      rut_depth_m: 0.07
      rut_width_m: 0.8
      rut_spacing_m: 2.6
      pothole_density: 0.6
      pothole_radius_min_m: 0.2
      pothole_radius_max_m: 0.7
      pothole_depth_m: 0.12
      washboard_amplitude_m: 0.02
      washboard_wavelength_m: 0.7
      washboard_fraction: 0.5
      roughness_m: 0.012
      puddle_density: 0.5
      reflectivity: 0.2

puddles:
  - {road: access, at_m: 62, offset_m: 2.0, length_m: 3, width_m: 1.5}

objects:
  - {type: rock, road: access, at_m: 30, to_m: 480, scatter: true, count: 30, size_range_m: [0.2, 1.5]}
  - {type: pickup, road: access, at_m: 150, offset_m: 4.6, heading_deg: 5}
  - {type: person, road: access, at_m: 210, offset_m: -3.8, speed_mps: 1.1}
  - {type: cone, road: access, at_m: 146, offset_m: 3.2, count: 3, spacing_m: 4}
  - {type: haul_truck_small, road: access, at_m: 300, offset_m: 0, heading_deg: 180, speed_mps: 3}

live:
  route:
    - {road: access, from_m: 10}
  lane_offset_m: 0
  speed_kmh: 24                  # slower in the curves (max_lateral_accel)
  max_lateral_accel: 1.2
  shake:                         # a rough road: strong rocking, bounce and vibration
    roll_deg: 1.5
    pitch_deg: 1.2
    freq_min_hz: 0.5
    freq_max_hz: 1.5
    bounce_m: 0.05
    bounce_min_hz: 1.0
    bounce_max_hz: 2.0
    jitter_deg: 0.08
    jitter_hz: 14
    suspension_hz: 1.8
    suspension_damping: 0.25

survey:
  lane_offset_m: 0.5
  speed_kmh: 15
  shake: {roll_deg: 1.0, pitch_deg: 0.8, bounce_m: 0.03}

lidar:
  dust_density: 0.015            # light dust: spurious returns within 12 m
  dust_max_range_m: 12
  range_sigma_m: 0.03
  temperature_c: 46
  temperature_drift_c_per_min: 0.8
