# pitsegd configuration. Every field is optional: one left out keeps the default shown here
# (this file is the defaults; `pitsegd --print-config` prints the effective configuration).
# Check a file with `pitsegd --check-config --config FILE`; override one field on the command
# line with `--set field.path=value`. Relative paths are relative to the working directory.
mode: live                              # live | replay | bench: where the inputs come from
rig: /etc/pitseg/rig.yaml               # extrinsics and map origin (format: config/rig.yaml)
map: ""                                 # prior map folder (pitseg map build); "" = none: every frame falls back

lidar:                                  # RS-LiDAR-M1 input: UDP sockets (live, bench) or a pcap (replay)
  bind_address: 0.0.0.0                 # live/bench: local address of the MSOP/DIFOP sockets
  msop_port: 6699                       # point packets (0 = any free port, tests)
  difop_port: 7788                      # device info packets
  multicast_group: ""                   # join this IPv4 group when the sensor sends multicast
  multicast_interface: ""               # local address for the join ("" = any)
  receive_buffer_bytes: 8388608         # SO_RCVBUF request (the kernel may cap it: net.core.rmem_max)
  pcap: ""                              # replay: the capture (lidar.pcap of a recording)

nav:                                    # CGI-610 input
  source: serial                        # none | serial | socketcan | cannelloni | capture (live: serial, socketcan; bench: serial (a pty), cannelloni; replay: capture)
  device: /dev/ttyUSB0                  # serial: device, udev link or pty path
  baud: 460800                          # serial: baud rate (the CGI-610 default is 460800)
  can_interface: can0                   # socketcan: interface (can0, vcan0)
  cannelloni_bind: 0.0.0.0              # cannelloni: local address
  cannelloni_port: 20000                # cannelloni: local UDP port
  cannelloni_remote: ""                 # cannelloni: accept datagrams only from this address ("" = any)
  can_protocol: v2                      # CAN: v1 | v2, the unit's CAN protocol version
  can_byte_order: intel                 # CAN: intel | motorola
  can_base_id: 800                      # CAN: id of the first message (0x320 = 800)
  can_extended_ids: false               # CAN: the ids are 29-bit
  capture: ""                           # replay: nav.gpchc (raw serial bytes) or nav.candump.log
  capture_format: auto                  # replay: auto | serial | candump

replay:                                 # replay mode only
  speed: 1.0                            # 1 = real time, 4 = four times faster (the core period shrinks with it)
  loop: false                           # start again at the end, times shifted by the recording's span (soak tests)
  exit_at_end: true                     # stop once the whole recording has been published

core:                                   # the 10 Hz core loop
  period_ms: 100                        # deadline grid of the core loop (CLOCK_MONOTONIC, absolute)
  wake_on_frame: true                   # a complete frame wakes the loop at once (low latency); false: frames are taken on the grid only
  nav_wait_ms: 60                       # hold a frame at most this long for nav covering its last point (then extrapolate: NAV_LATE)
  deadline_tolerance_ms: 20             # woken for a tick later than this: a deadline miss (so is a frame not segmented within one period)
  sensor_silent_ms: 500                 # no lidar frame for this long: SENSOR_SILENT
  nav_silent_ms: 500                    # no nav sample for this long: NAV_SILENT
  frame_pool: 6                         # preallocated frames, ~3 MB each (empty pool: the frame is dropped and counted)
  result_pool: 4                        # preallocated label buffers between core and publisher
  nav_ring: 1024                        # nav samples in flight to the core (full: dropped and counted)
  pose_buffer: 4096                     # poses kept for interpolation (4096 = 200 s at 20 Hz)
  segmenter:                            # segmentation settings (the rest keep the core's defaults, as `pitseg run`)
    deskew: true                        # each packet at its own pose
    use_roi: true                       # ROI from the map's boundaries
    use_registration: true              # register every frame to the map
    registration_stage2: true           # registration stage 2 ([tx, ty, yaw] on boundary structure)
    registration_warm_start: true       # registration also runs from the last good correction when it is 0.5 deg / 0.25 m or more, and again from its own result when it moves that far; the lower stage-2 fit x stage-1 RMS wins
    use_fallback: true                  # map-free fallback where the map cannot be used (else: unclassified)
    min_fix: rtk-float                  # worse nav falls back: none | dead-reckoning | single | dgps | rtk-float | rtk-fixed
    min_coverage: 0.25                  # fraction of valid points on mapped cells needed
    fallback_min_uncovered: 0.05        # partly off the map: the fallback labels the off-map points from this share of the valid points
    fallback_reach_quantile: 0.99       # partly off the map: the fallback reaches this share of the off-map points (1: all)
    fallback_min_unlabelled: 0.0        # off-map points extrapolation leaves unclassified: the fallback labels them from this share of the valid points (0: never)
    carry_correction_ms: 2000           # registration starved of ground points: apply the last good correction up to this old instead of falling back (0: never)
    continue_sector_deg: 0.5            # off-map points past extrapolation's reach: the live scan carries the ground on per azimuth sector this wide (0: off)
    continue_tolerance_m: 0.12          # that carried ground: a point this high above it (plus 2 cm per m of gap) is still ground
    continue_lateral_deg: 2.0           # that carried ground: a sector left without it (behind an occluder) takes it from the sectors this many degrees either side (0: off)
    background_k: 3.0                   # non-ground beyond k sigma of the cell's ground height
    frozen: false                       # never update the map's Gaussians online
    update_rate: 0.01                   # online update rate p per cell and frame (paper eq. 11)
    obstacle_margin_m: 0.1              # obstacle completion: only points this far above the threshold mark an obstacle, m
    obstacle_foot_radius_m: 0.15        # obstacle feet: a ground point this close under a steep obstacle point is non-ground, m (0: off)
    roi_offset_m: 0.0                   # grow (+) or shrink (-) the ROI, m
    roi_ahead_m: 50.0                   # ROI window ahead of the vehicle, m
    roi_behind_m: 10.0                  # ROI window behind the vehicle, m
    roi_side_m: 50.0                    # ROI window to each side, m
    roi_close_radius_m: 2.5             # berm gaps up to about 2x this wide are closed before the flood fill, m (0: off)
    roi_blind_radius_m: 25.0            # the ROI fill stops at land the map never saw, but not this close to a vehicle on such land (a survey start), m
    registration_shrink_m: 1.5          # registration stage 1 uses the ROI shrunk by this, m (paper: 1.5)

output:                                 # where labels go
  shm:                                  # POSIX shared memory (docs/outputs.md)
    enabled: true                       # publish into shared memory
    name: /pitseg                       # shm_open name ('/name'; the segment is /dev/shm/name)
    slots: 4                            # frames kept; a reader has slots x period to copy one
    max_points: 157500                  # points per slot (157500 holds a dual-return frame)
    mode: 0644                          # permissions of the segment (octal)
  udp:                                  # label datagrams (docs/outputs.md)
    enabled: true                       # send label datagrams
    address: 127.0.0.1                  # destination IPv4, unicast or multicast (224.0.0.0/4)
    port: 7700                          # destination port
    multicast_interface: ""             # local IPv4 for multicast output ("" = routing table)
    ttl: 1                              # multicast hops
    max_datagram: 1392                  # UDP payload bytes per datagram, 64..1399 (no IP fragmentation)
  label_folder: ""                      # also write NNNNNN.label + frames.csv here ("" = off; demo, tests)
  status_interval_ms: 1000              # status datagrams, the shm status block, systemd STATUS

realtime:                               # optional real-time setup; each step fails softly with a warning
  mlockall: false                       # lock all memory (needs CAP_IPC_LOCK or RLIMIT_MEMLOCK)
  lidar:
    priority: 0                         # SCHED_FIFO priority 1..99 for the lidar thread; 0 = normal scheduling
    cpu: -1                             # pin the lidar thread to this CPU; -1 = any
  nav:
    priority: 0                         # SCHED_FIFO priority 1..99 for the nav thread; 0 = normal scheduling
    cpu: -1                             # pin the nav thread to this CPU; -1 = any
  core:
    priority: 0                         # SCHED_FIFO priority 1..99 for the core thread; 0 = normal scheduling
    cpu: -1                             # pin the core thread to this CPU; -1 = any
  publish:
    priority: 0                         # SCHED_FIFO priority 1..99 for the publish thread; 0 = normal scheduling
    cpu: -1                             # pin the publish thread to this CPU; -1 = any

log:                                    # logging (stderr; journald priority prefixes under systemd)
  level: info                           # trace | debug | info | warn | error
  file: ""                              # also log to this file, reopened on SIGHUP ("" = stderr only)
  fault_interval_s: 10                  # repeated faults are counted and summarised at most this often
