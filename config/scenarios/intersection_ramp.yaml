# intersection_ramp: a wide pit-floor haul road (east-west) with a T intersection where a ramp
# leaves to the north and climbs out of the pit at 9 % (curving right near the top), and a
# Y intersection further east where a spur runs south-east into a loading area with a shovel.
# The live drive comes along the main road, turns left at the T and climbs the ramp. Berms
# open where roads meet. Every field is documented in docs/simulator.md; fields left out keep
# their defaults. Frame: local ENU at the rig's origin; headings counter-clockwise from east;
# lateral offsets + to the left of the road's direction of travel.

name: intersection_ramp
seed: 7
start_utc: "2024-05-14T03:30:00Z"
duration_s: 30

world:
  cell_m: 0.1
  view_margin_m: 200
  ground_slope_deg: 15
  toe_band_m: 0.25

roads:
  - id: main                     # pit floor road
    start_xy: [-200, 0]
    heading_deg: 0
    elevation_m: 0
    width_m: 30
    crossfall_pct: 1.0
    crown_pct: 1.0               # two-way crown on the wide floor road
    edge_wander_m: 1.5
    segments:
      - {length_m: 560, radius_m: 0, grade_pct: 0}
    left:                        # north: pit floor beyond the berm
      berm: {height_m: 1.5, slope_deg: 35, crest_m: 0.5}
      beyond: flat
    right:                       # south: the pit wall
      berm: {height_m: 1.7, slope_deg: 37, crest_m: 0.6}
      beyond: wall
      setback_m: 4
      face_height_m: 12
      face_deg: 72
      bench_width_m: 10
      benches: 2
    surface:
      undulation_m: 0.07
      pothole_density: 0.12
      rut_depth_m: 0.03
      washboard_fraction: 0.15
      puddle_density: 0.3

  - id: ramp                     # T intersection: leaves main to the left (north) and climbs
    branch: {road: main, at_m: 150, angle_deg: 90}
    width_m: 22
    crossfall_pct: -2.0          # falls to the left (outer, drop side)
    edge_wander_m: 1.2
    flare_m: 9                   # rounded corners at the mouth
    flare_length_m: 25
    segments:
      - {length_m: 40, radius_m: 0, grade_pct: 0}
      - {length_m: 220, radius_m: 0, grade_pct: 9}
      - {length_m: 160, radius_m: -110, grade_pct: 9}
      - {length_m: 120, radius_m: 0, grade_pct: 6}
    left:                        # outer edge: berm on the crest, falling to the pit floor
      berm: {height_m: 1.8, slope_deg: 37, crest_m: 0.6}
      beyond: drop
      setback_m: 1.0
      face_height_m: 12
      face_deg: 60
      bench_width_m: 8
      level_m: 0                 # the pit floor: faces only where the ramp is above it
    right:                       # inner edge: cut into the pit wall
      berm: {height_m: 1.4, slope_deg: 34, crest_m: 0.4}
      beyond: wall
      setback_m: 3
      face_height_m: 12
      face_deg: 70
      benches: 2
    surface:
      undulation_m: 0.1
      rut_depth_m: 0.05
      pothole_density: 0.25
      washboard_amplitude_m: 0.018
      washboard_fraction: 0.4

  - id: spur                     # Y intersection: a spur south-east to a loading area
    branch: {road: main, at_m: 380, angle_deg: -35}
    width_m: 24
    crossfall_pct: 0.5
    edge_wander_m: 1.8
    flare_m: 6
    segments:
      - {length_m: 130, radius_m: 0, grade_pct: -1}
    left:
      berm: {height_m: 1.6, slope_deg: 36}
      beyond: flat
    right:
      berm: {height_m: 1.6, slope_deg: 36}
      beyond: wall
      face_height_m: 10
      face_deg: 68
      benches: 1

puddles:
  - {road: main, at_m: 120, offset_m: -6, length_m: 6, width_m: 2.5}
  - {road: ramp, at_m: 25, offset_m: 3, length_m: 3, width_m: 2}

piles:
  - {at_xy: [60, 45], radius_m: 13, height_m: 7}
  - {at_xy: [330, 40], radius_m: 9, height_m: 4.5}

objects:
  - {type: shovel, road: spur, at_m: 118, offset_m: 0, heading_deg: 0}
  - {type: haul_truck_large, road: spur, at_m: 100, offset_m: -8, heading_deg: 175}
  - {type: haul_truck_small, road: ramp, at_m: 230, offset_m: 5, heading_deg: 180, speed_mps: 6}
  - {type: haul_truck_large, road: main, at_m: 300, offset_m: 7, heading_deg: 180, speed_mps: 8}
  - {type: pickup, road: main, at_m: 175, offset_m: 12.5, heading_deg: 0}
  - {type: person, road: main, at_m: 178, offset_m: 14.0}
  - {type: person, road: main, at_m: 172, offset_m: 11.0, heading_deg: -90, speed_mps: 0.9}
  - {type: cone, road: main, at_m: 128, offset_m: -13, count: 4, spacing_m: 3}
  - {type: barrier, road: main, at_m: 470, offset_m: -3, heading_deg: 90, in_survey: true}
  - {type: barrier, road: main, at_m: 470, offset_m: -6.2, heading_deg: 90, in_survey: true}
  - {type: barrier, road: main, at_m: 470, offset_m: -9.4, heading_deg: 90, in_survey: true}
  - {type: barrier, road: main, at_m: 470, offset_m: -12.6, heading_deg: 90, in_survey: true}
  - {type: rock, road: ramp, at_m: 20, to_m: 300, scatter: true, count: 22, size_range_m: [0.2, 1.5]}
  - {type: rock, road: main, at_m: 30, to_m: 200, scatter: true, count: 10, size_range_m: [0.2, 0.8]}

live:
  route:
    - {road: main, from_m: 30, to_m: 150}
    - {road: ramp, from_m: 0}
  lane_offset_m: -5.5
  speed_kmh: 32
  max_lateral_accel: 1.5         # slows for the turn at the T
  shake: {roll_deg: 0.7, pitch_deg: 0.6, bounce_m: 0.035, jitter_deg: 0.05}

survey:                          # the same way, other wheel track, slower
  route:
    - {road: main, from_m: 20, to_m: 150}
    - {road: ramp, from_m: 0}
  lane_offset_m: -3
  speed_kmh: 22

lidar:
  range_sigma_m: 0.03
  temperature_c: 41
