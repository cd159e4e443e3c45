# pitseg prior map (docs/formats.md). Tiles are in tiles/.
format: pitseg-map
format_version: 1
origin:
  latitude_deg: -23.359999999999999
  longitude_deg: 119.73
  height_m: 600
cell_size_m: 0.5
tile_cells: 128
layers: [ground_plane, ground_var, ground_count, count, z_min, z_max, class, flags, mean, cov, boundary_points]
tiles:
  - [0, 0]
  - [-1, 0]
  - [0, -1]
inputs:
  - survey_1.pcap
  - survey_1.nav
build:
  points: 123456
  tool: pitseg map build
