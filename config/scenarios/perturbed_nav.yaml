# perturbed_nav: an ordinary haul road (gentle 150 m curves, 4 % grade) driven with a degraded
# CGI-610: biases and drifts in z, roll, pitch, yaw and x/y, an RTK float window, a single-point
# window and a dropout. The survey's navigation is clean RTK. Use it to check that registration
# recovers from poor nav and that degraded states are reported.
# Every field is documented in docs/simulator.md; fields left out keep their defaults.
# Frame: local ENU at the rig's origin; headings counter-clockwise from east; lateral offsets
# + to the left of the road's direction of travel.

name: perturbed_nav
seed: 11
start_utc: "2024-05-14T07:45:00Z"
duration_s: 30

roads:
  - id: haul
    start_xy: [0, 0]
    heading_deg: 100
    elevation_m: -60
    width_m: 22
    crossfall_pct: 2.0
    edge_wander_m: 1.0
    segments:
      - {length_m: 120, radius_m: 0, grade_pct: 4}
      - {length_m: 160, radius_m: 150, grade_pct: 4}
      - {length_m: 100, radius_m: 0, grade_pct: 3}
      - {length_m: 180, radius_m: -150, grade_pct: 4}
    left:
      berm: {height_m: 1.5, slope_deg: 35}
      beyond: wall
      face_height_m: 12
      face_deg: 68
      benches: 2
    right:
      berm: {height_m: 1.7, slope_deg: 36}
      beyond: drop
      face_height_m: 12
      face_deg: 64
      benches: 2
    surface:
      undulation_m: 0.08
      pothole_density: 0.2
      rut_depth_m: 0.04

objects:
  - {type: haul_truck_large, road: haul, at_m: 260, offset_m: 5.5, heading_deg: 180, speed_mps: 8}
  - {type: haul_truck_small, road: haul, at_m: 140, offset_m: -8.5}
  - {type: rock, road: haul, at_m: 30, to_m: 400, scatter: true, count: 15, size_range_m: [0.2, 1.0]}
  - {type: cone, road: haul, at_m: 180, offset_m: -9, count: 4, spacing_m: 3}

live:
  route:
    - {road: haul, from_m: 15}
  lane_offset_m: -5
  speed_kmh: 32
  nav:
    rate_hz: 20
    errors:                       # seconds since the start of the drive
      - {kind: bias, axis: z, value: 0.30, from_s: 3, to_s: 27, ramp_s: 2}      # metres
      - {kind: bias, axis: roll, value: 0.5, from_s: 0, to_s: 30, ramp_s: 0}    # degrees
      - {kind: drift, axis: pitch, value: 0.02, from_s: 2, to_s: 30}           # degrees per s
      - {kind: bias, axis: yaw, value: 0.8, from_s: 10, to_s: 28, ramp_s: 3}   # degrees (heading)
      - {kind: bias, axis: x, value: 0.3, from_s: 0, to_s: 30, ramp_s: 0}      # metres east
      - {kind: drift, axis: y, value: 0.01, from_s: 5, to_s: 30}               # metres per s
      - {kind: float, from_s: 8, to_s: 14}                                     # RTK float
      - {kind: single, from_s: 18, to_s: 21}                                   # single point
      - {kind: dropout, from_s: 24, to_s: 25.5}                                # no output

survey:
  lane_offset_m: -4
  speed_kmh: 28
