# A scenario with a mistake on line 8 (for the pitseg sim error test).
name: bad
roads:
  - id: main
    segments: [{length_m: 200}]
live:
  route: [{road: main}]
  speed_kmh: 300
