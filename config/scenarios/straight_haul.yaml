# straight_haul: a straight, two-lane haul road along a bench, cut into the pit wall on its
# left (north) and on the crest of a drop on its right (south), with safety berms both sides.
# Traffic: an oncoming ultra-class truck, a parked rigid truck, a pickup and people at a
# roadside stop, cones, a jersey-barrier road block, fresh rockfall on the road.
# Every field is documented in docs/simulator.md; fields left out keep their defaults.
# Frame: local ENU at the rig's origin (metres); headings are degrees counter-clockwise from
# east; lateral offsets are + to the left of the road's direction of travel.

name: straight_haul
seed: 1                          # master seed; `pitseg sim --seed` overrides it
start_utc: "2024-05-14T02:00:00Z"  # sensor time of the first frame (M1 psn 1)
duration_s: 30                   # live drive; the survey drive lasts as long (survey_duration_s)

world:
  cell_m: 0.1                    # height-field cell
  view_margin_m: 200             # terrain is built this far around both drives (lidar range)
  ground_slope_deg: 15           # shoulder / bench floor steeper than this is non-ground
  toe_band_m: 0.25               # +- band at berm and wall toes labelled 3 (ignore)

roads:
  - id: main
    start_xy: [-120, 0]          # centreline start
    heading_deg: 0               # runs east
    elevation_m: 0
    width_m: 25                  # running surface, edge to edge
    crossfall_pct: 2.0           # falls to the right (towards the drop) for drainage
    crown_pct: 0.0
    edge_wander_m: 1.2           # irregular edges, multi-scale, +-1.2 m
    segments:                    # centreline pieces; radius 0 = straight
      - {length_m: 300, radius_m: 0, grade_pct: 0.0}
      - {length_m: 250, radius_m: 0, grade_pct: 2.5}
      - {length_m: 300, radius_m: 0, grade_pct: 0.0}
    left:                        # cut side: berm, then benches going up
      shoulder_m: 0.6
      berm: {height_m: 1.6, height_jitter: 0.12, slope_deg: 36, crest_m: 0.5}
      beyond: wall
      setback_m: 3.0             # ditch / catch strip between berm and wall toe
      face_height_m: 12          # per bench
      face_deg: 70
      bench_width_m: 9
      benches: 2
      face_roughness_m: 0.35
    right:                       # fill side: berm on the crest, then benches going down
      shoulder_m: 0.5
      berm: {height_m: 1.8, height_jitter: 0.1, slope_deg: 37, crest_m: 0.6}
      beyond: drop
      setback_m: 1.5
      face_height_m: 12
      face_deg: 65
      bench_width_m: 14
      benches: 2
      face_roughness_m: 0.3
    surface:
      undulation_m: 0.08         # metre-scale undulation amplitude
      undulation_wavelength_m: 8
      rut_depth_m: 0.04
      rut_width_m: 0.9
      rut_spacing_m: 4.2         # haul-truck track width
      pothole_density: 0.15      # per 100 m² of road
      pothole_radius_min_m: 0.2
      pothole_radius_max_m: 0.6
      pothole_depth_m: 0.08
      washboard_amplitude_m: 0.012
      washboard_wavelength_m: 0.8
      washboard_fraction: 0.25   # share of the road length that is corrugated
      roughness_m: 0.008         # gravel
      puddle_density: 0.2        # random puddles per 1000 m² of road
      reflectivity: 0.22

puddles:                         # listed puddles (plus the random ones above)
  - {road: main, at_m: 95, offset_m: -2.5, length_m: 5, width_m: 2.2}
  - {road: main, at_m: 180, offset_m: 7, length_m: 3, width_m: 1.6}

piles:                           # spoil piles on the lower bench
  - {at_xy: [210, -40], radius_m: 11, height_m: 6}

objects:
  - {type: haul_truck_large, road: main, at_m: 330, offset_m: 6, heading_deg: 180, speed_mps: 9}
  - {type: haul_truck_small, road: main, at_m: 215, offset_m: -9.5, heading_deg: 4}
  - {type: pickup, road: main, at_m: 120, offset_m: 9.3, heading_deg: 8}
  - {type: person, road: main, at_m: 124, offset_m: 10.8}
  - {type: person, at_xy: [150, -16], heading_deg: 90, speed_mps: 1.2}   # walks across the road
  - {type: cone, road: main, at_m: 114, offset_m: 7.0, count: 5, spacing_m: 2.5}
  - {type: barrier, road: main, at_m: 400, offset_m: -8.5, count: 3, spacing_m: 3.1, in_survey: true}
  - {type: rock, road: main, at_m: 40, to_m: 450, scatter: true, count: 25, size_range_m: [0.2, 1.2]}
  - {type: rock, road: main, at_m: 160, offset_m: 1.5, size_m: 1.4}

live:                            # today's drive
  route:
    - {road: main, from_m: 20}   # to the road's end
  lane_offset_m: -6              # right-hand lane
  speed_kmh: 30
  shake:
    roll_deg: 0.6
    pitch_deg: 0.5
    freq_min_hz: 0.5
    freq_max_hz: 1.5
    bounce_m: 0.03
    bounce_min_hz: 1.0
    bounce_max_hz: 2.0
    jitter_deg: 0.04
    jitter_hz: 12
  vehicle: {wheelbase_m: 4.6, track_m: 2.8, tyre_footprint_m: 0.5}
  nav:
    rate_hz: 20                  # CGI-610 output rate
    xy_sigma_m: 0.012            # RTK fixed
    z_sigma_m: 0.02
    att_sigma_deg: 0.03
    yaw_sigma_deg: 0.05

survey:                          # the mapping drive, before today's rocks and traffic
  lane_offset_m: -3              # nearer the centre, a little slower
  speed_kmh: 25

lidar:
  range_sigma_m: 0.025
  range_sigma_per_100m: 0.02
  max_range_10pct_m: 180
  dropout: 0.002
  temperature_c: 38
  temperature_drift_c_per_min: 0.5
