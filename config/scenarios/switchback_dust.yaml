# switchback_dust: an 18 m ramp climbing a pit wall at 8-10 % through a 26 m hairpin, wall on the
# inside, a drop behind the berm outside, onto a dump pad with a stockpile; heavy dust kicked up
# around the truck (a return every ~30 m of ray within 15 m), oncoming and parked traffic, a
# person, cones, rockfall. The live drive's CGI-610 heading drifts by 0.15 degrees/s for 20 s
# while it still reports RTK fixed (3 degrees at the end), then comes good in one step. The
# survey is clean and covers the live route. Added after the scenarios above were tuned on: a
# check that nothing was fitted to them.
# Every field is documented in docs/simulator.md; fields left out keep their defaults.
# Frame: local ENU at the rig's origin; headings counter-clockwise from east; lateral offsets
# + to the left of the road's direction of travel.

name: switchback_dust
seed: 911
start_utc: "2024-06-02T11:20:00Z"
duration_s: 30
survey_duration_s: 60

world:
  cell_m: 0.1
  view_margin_m: 200
  ground_slope_deg: 15
  toe_band_m: 0.25

roads:
  - id: ramp
    start_xy: [0, 0]
    heading_deg: 75
    elevation_m: -30
    width_m: 18
    crossfall_pct: -2.5
    edge_wander_m: 1.3
    segments:
      - {length_m: 60, radius_m: 0, grade_pct: 10}
      - {length_m: 80, radius_m: 26, grade_pct: 8}     # the hairpin, left
      - {length_m: 90, radius_m: 0, grade_pct: 10}
      - {length_m: 60, radius_m: -70, grade_pct: 4}
      - {length_m: 120, radius_m: 0, grade_pct: 0}
    left:                        # inside: the wall
      berm: {height_m: 1.6, slope_deg: 36, crest_m: 0.5}
      beyond: wall
      setback_m: 2
      face_height_m: 14
      face_deg: 68
      bench_width_m: 7
      benches: 2
    right:                       # outside: a drop behind the berm
      berm: {height_m: 1.9, slope_deg: 38, crest_m: 0.5}
      beyond: drop
      setback_m: 1.2
      face_height_m: 12
      face_deg: 60
      bench_width_m: 9
      benches: 2
    surface:
      undulation_m: 0.1
      rut_depth_m: 0.05
      pothole_density: 0.35
      washboard_fraction: 0.3
      puddle_density: 0.3
  - id: pad                      # the dump pad, off the top of the ramp
    branch: {road: ramp, at_m: 330, angle_deg: -60}
    width_m: 40
    crossfall_pct: 1.0
    edge_wander_m: 2.0
    segments:
      - {length_m: 90, radius_m: 0, grade_pct: 0}
    sides:
      berm: {height_m: 2.2, slope_deg: 36, crest_m: 0.8}
      beyond: flat

piles:
  - {at_xy: [120, 330], radius_m: 8, height_m: 4}

objects:
  - {type: rock, road: ramp, at_m: 20, to_m: 400, scatter: true, count: 28, size_range_m: [0.2, 1.2]}
  - {type: cone, road: ramp, at_m: 250, offset_m: -6, count: 4, spacing_m: 3}
  - {type: person, road: ramp, at_m: 180, offset_m: 6.5, speed_mps: 1.2}
  - {type: pickup, road: ramp, at_m: 120, offset_m: 5.5, heading_deg: 180, speed_mps: 5}
  - {type: haul_truck_large, road: ramp, at_m: 300, offset_m: 4.5, heading_deg: 180, speed_mps: 4}
  - {type: barrier, road: pad, at_m: 60, offset_m: 8, heading_deg: 90, in_survey: true}

live:
  route:
    - {road: ramp, from_m: 5}
  lane_offset_m: -4
  speed_kmh: 28
  max_lateral_accel: 1.3
  shake: {roll_deg: 1.0, pitch_deg: 0.8, bounce_m: 0.04}
  nav:
    errors:
      - {kind: drift, axis: yaw, value: 0.15, from_s: 5, to_s: 25}   # degrees per s (heading)

survey:
  lane_offset_m: 3
  speed_kmh: 16

lidar:
  dust_density: 0.03             # heavy dust: returns per metre of ray
  dust_max_range_m: 15
  range_sigma_m: 0.03
