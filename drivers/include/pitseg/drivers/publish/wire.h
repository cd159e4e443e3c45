/* pitseg output wire formats: the POSIX shared-memory segment and the UDP label datagrams
 * (docs/outputs.md). Defined once, here, for C and C++ readers and the writers; no dependencies
 * beyond <stdint.h>. All integers and floats are little-endian, every field naturally aligned; the
 * sizes and offsets below are checked by static asserts and by golden-byte tests
 * (tests/unit/publish_wire_test.cpp). Readers in other languages mirror these layouts
 * (daemon/python/pitseg_shm.py).
 *
 * Versioning: a reader must check magic and version and refuse a version it does not know.
 * Fields are only ever appended inside reserved space; a new meaning for an existing field bumps
 * the version. */
#ifndef PITSEG_DRIVERS_PUBLISH_WIRE_H
#define PITSEG_DRIVERS_PUBLISH_WIRE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
#define PITSEG_WIRE_ASSERT(cond, msg) static_assert(cond, msg)
extern "C" {
#else
#define PITSEG_WIRE_ASSERT(cond, msg) _Static_assert(cond, msg)
#endif

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "pitseg wire structs are little-endian and mapped directly: big-endian hosts need byte swaps"
#endif

/* ---------------------------------------------------------------------------------------------
 * Status flags: degraded states. The same bits appear per frame (pitseg_slot_meta.flags,
 * pitseg_udp_frame_end.flags: what applied to that frame) and for the daemon as a whole
 * (pitseg_status.flags: what applies now). */
#define PITSEG_FLAG_NO_NAV              (1u << 0)  /* no usable pose (no nav, nav gap, out of range) */
#define PITSEG_FLAG_NO_RTK              (1u << 1)  /* pose fix below RTK float */
#define PITSEG_FLAG_NO_MAP              (1u << 2)  /* no map configured, or no tile around the vehicle */
#define PITSEG_FLAG_REGISTRATION_FAILED (1u << 3)  /* registration failed a check: fallback */
#define PITSEG_FLAG_SENSOR_SILENT       (1u << 4)  /* no lidar frame for core.sensor_silent_ms */
#define PITSEG_FLAG_FALLBACK            (1u << 5)  /* whole frame labelled by the map-free fallback */
#define PITSEG_FLAG_LOW_COVERAGE        (1u << 6)  /* too few points on mapped cells: fallback */
#define PITSEG_FLAG_FRAME_INCOMPLETE    (1u << 7)  /* packets missing in the frame */
#define PITSEG_FLAG_NAV_LATE            (1u << 8)  /* nav did not cover the frame in time: extrapolated */
#define PITSEG_FLAG_MAP_ERROR           (1u << 9)  /* a map tile failed to load (rest of the map serves) */
#define PITSEG_FLAG_DEADLINE_MISS       (1u << 10) /* frame: segmented later than one period after it was
                                                      complete; status: a deadline missed in the last interval */
#define PITSEG_FLAG_FRAMES_LOST         (1u << 11) /* frames skipped or dropped (status: last interval) */
#define PITSEG_FLAG_NAV_SILENT          (1u << 12) /* no navigation sample for core.nav_silent_ms */
#define PITSEG_FLAG_INPUT_ENDED         (1u << 13) /* replay: the recording has ended */
#define PITSEG_FLAG_STOPPING            (1u << 14) /* the daemon is shutting down */

/* Daemon modes (pitseg_status.mode). */
#define PITSEG_MODE_LIVE   1u
#define PITSEG_MODE_REPLAY 2u
#define PITSEG_MODE_BENCH  3u

/* The daemon's state and counters, in the shared-memory header (under its own seqlock) and in
 * every UDP STATUS datagram. Counters count since the daemon started. 256 bytes. */
typedef struct pitseg_status {
  int64_t update_mono_ns;        /*   0 CLOCK_MONOTONIC when written */
  int64_t update_real_ns;        /*   8 CLOCK_REALTIME when written, ns since the Unix epoch */
  uint32_t flags;                /*  16 PITSEG_FLAG_* active now */
  uint32_t mode;                 /*  20 PITSEG_MODE_* */
  uint64_t frames_received;      /*  24 frames that arrived (delivered, or lost for want of a buffer) */
  uint64_t frames_published;     /*  32 frames segmented and handed to the outputs */
  uint64_t frames_skipped;       /*  40 older complete frames the core passed over (newest wins) */
  uint64_t frames_dropped;       /*  48 frames lost for want of a free buffer (pool empty) */
  uint64_t deadline_misses;      /*  56 frames later than a period, ticks woken late, periods stalled */
  uint64_t packets_received;     /*  64 MSOP packets accepted */
  uint64_t packets_missing;      /*  72 packets missing from delivered frames */
  uint64_t packets_rejected;     /*  80 datagrams rejected (length, magic, port, psn) */
  uint64_t nav_samples;          /*  88 navigation epochs decoded */
  uint64_t nav_rejected;         /*  96 sentences/frames rejected by the parser, ring overflows */
  uint64_t frames_fallback;      /* 104 frames labelled wholly by the fallback */
  uint64_t output_errors;        /* 112 UDP datagrams not sent, label files not written */
  float frame_rate_hz;           /* 120 frames received per second, last status interval */
  float publish_rate_hz;         /* 124 frames published per second, last interval */
  float nav_rate_hz;             /* 128 nav samples per second, last interval */
  float latency_p50_ms;          /* 132 last packet received -> published, last interval */
  float latency_p99_ms;          /* 136 */
  float latency_max_ms;          /* 140 */
  float core_p99_ms;             /* 144 segmentation time p99, last interval */
  uint8_t nav_fix;               /* 148 latest navigation fix (0 none .. 5 RTK fixed) */
  uint8_t reserved0[3];          /* 149 */
  uint32_t tiles_loaded;         /* 152 map tiles in memory */
  uint32_t reserved1;            /* 156 */
  uint64_t reserved[12];         /* 160 .. 255 */
} pitseg_status;
PITSEG_WIRE_ASSERT(sizeof(pitseg_status) == 256, "pitseg_status is 256 bytes");
PITSEG_WIRE_ASSERT(offsetof(pitseg_status, frames_received) == 24, "status layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_status, frame_rate_hz) == 120, "status layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_status, nav_fix) == 148, "status layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_status, tiles_loaded) == 152, "status layout");

/* ---------------------------------------------------------------------------------------------
 * Shared memory: one segment (shm_open name, default "/pitseg"):
 *   [0, 4096)                     pitseg_shm_header
 *   [4096 + k * slot_stride, ...) slot k of slot_count: pitseg_slot_meta, then the per-point
 *                                 arrays at the offsets the header gives (relative to the slot)
 * The writer fills slots round robin. Each slot has its own seqlock (meta.seq): odd while the
 * writer is inside; a reader copies the slot and accepts it only when seq was even and unchanged
 * across the copy. Readers never write to the segment; the writer never waits for a reader. */
#define PITSEG_SHM_MAGIC 0x4D475350u /* bytes 'P' 'S' 'G' 'M' */
#define PITSEG_SHM_VERSION 1u
#define PITSEG_SHM_HEADER_SIZE 4096u
#define PITSEG_SHM_META_SIZE 512u
#define PITSEG_SHM_ARRAY_ALIGN 64u
#define PITSEG_SHM_NO_SLOT 0xFFFFFFFFu

/* pitseg_shm_header.writer_state */
#define PITSEG_WRITER_RUNNING   1u /* heartbeat advancing */
#define PITSEG_WRITER_STOPPED   2u /* clean shutdown: the last frames stay readable */
#define PITSEG_WRITER_ABANDONED 3u /* a new writer replaced this segment: re-open by name */

typedef struct pitseg_shm_header {
  uint32_t magic;                /*   0 PITSEG_SHM_MAGIC */
  uint16_t version;              /*   4 PITSEG_SHM_VERSION */
  uint16_t reserved0;            /*   6 */
  uint32_t header_size;          /*   8 bytes before slot 0 (4096) */
  uint32_t slot_count;           /*  12 */
  uint32_t max_points;           /*  16 capacity of every per-point array */
  uint32_t meta_size;            /*  20 bytes of pitseg_slot_meta at the start of a slot (512) */
  uint64_t slot_stride;          /*  24 bytes per slot */
  uint64_t total_size;           /*  32 bytes of the whole segment */
  uint32_t labels_offset;        /*  40 in a slot: uint8 label per point (DESIGN.md label byte) */
  uint32_t x_offset;             /*  44 in a slot: float32 x per point, sensor frame, m */
  uint32_t y_offset;             /*  48 float32 y */
  uint32_t z_offset;             /*  52 float32 z */
  uint32_t intensity_offset;     /*  56 uint8 intensity per point */
  uint32_t time_offset;          /*  60 int32 per point: time after stamp_utc_us, microseconds */
  uint64_t writer_epoch;         /*  64 unique per writer start; changes on restart */
  int64_t writer_pid;            /*  72 */
  int64_t writer_start_real_ns;  /*  80 CLOCK_REALTIME at writer start */
  uint32_t writer_state;         /*  88 PITSEG_WRITER_* (atomic) */
  uint32_t latest_slot;          /*  92 slot of the newest complete frame, PITSEG_SHM_NO_SLOT (atomic) */
  uint64_t frames_written;       /*  96 frames written so far (atomic); latest = frames_written - 1 */
  int64_t heartbeat_mono_ns;     /* 104 CLOCK_MONOTONIC of the writer's latest tick (atomic, 10 Hz) */
  uint32_t status_seq;           /* 112 seqlock of status */
  uint32_t reserved1;            /* 116 */
  uint64_t reserved2[1];         /* 120 */
  pitseg_status status;          /* 128 .. 383 */
  uint8_t reserved3[PITSEG_SHM_HEADER_SIZE - 384];
} pitseg_shm_header;
PITSEG_WIRE_ASSERT(sizeof(pitseg_shm_header) == PITSEG_SHM_HEADER_SIZE, "header is one page");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, slot_stride) == 24, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, labels_offset) == 40, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, writer_epoch) == 64, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, writer_state) == 88, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, frames_written) == 96, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, heartbeat_mono_ns) == 104, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, status_seq) == 112, "header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_shm_header, status) == 128, "header layout");

/* Per-frame metadata at the start of each slot. 512 bytes. */
typedef struct pitseg_slot_meta {
  uint32_t seq;                  /*   0 seqlock (atomic): odd while being written */
  uint32_t point_count;          /*   4 points (= labels) in this frame, <= max_points */
  uint64_t frame_sequence;       /*   8 frame number from the assembler, 0-based (label folder NNNNNN) */
  uint64_t publish_index;        /*  16 0-based count of frames published before this one */
  int64_t stamp_utc_us;          /*  24 sensor time of the first packet, us since the Unix epoch */
  int64_t last_point_utc_us;     /*  32 sensor time of the latest point */
  int64_t reference_utc_us;      /*  40 the pose's time (stamp + reference offset) */
  int64_t host_first_real_ns;    /*  48 receive time of the first packet, CLOCK_REALTIME */
  int64_t host_last_real_ns;     /*  56 receive time of the last packet, CLOCK_REALTIME */
  int64_t publish_real_ns;       /*  64 when the slot was written, CLOCK_REALTIME */
  int64_t publish_mono_ns;       /*  72 the same, CLOCK_MONOTONIC */
  uint32_t flags;                /*  80 PITSEG_FLAG_* that applied to this frame */
  uint32_t valid_points;         /*  84 */
  uint32_t ground;               /*  88 points labelled ground */
  uint32_t nonground;            /*  92 */
  uint32_t unclassified;         /*  96 */
  uint32_t in_roi;               /* 100 points flagged 0x80 */
  uint32_t fallback_points;      /* 104 points flagged 0x40 */
  uint32_t packets_expected;     /* 108 */
  uint32_t packets_received;     /* 112 */
  uint32_t packets_missing;      /* 116 */
  uint8_t fallback_reason;       /* 120 0 none, 1 no nav, 2 nav gap, 3 nav quality, 4 no map, 5 low coverage, 6 registration failed */
  uint8_t registration_status;   /* 121 0 off, 1 ok, 2 failed */
  uint8_t pose_status;           /* 122 0 interpolated, 1 extrapolated, 2 gap, 3 out of range, 4 empty */
  uint8_t nav_fix;               /* 123 0 none, 1 dead reckoning, 2 single, 3 DGPS, 4 RTK float, 5 RTK fixed */
  uint8_t return_mode;           /* 124 MSOP byte 8 */
  uint8_t stage1_ok;             /* 125 */
  uint8_t stage2_ok;             /* 126 */
  uint8_t reserved0;             /* 127 */
  uint32_t frames_skipped_before;/* 128 frames the core skipped just before this one */
  float registration_rms_m;      /* 132 stage 1 inlier RMS residual, m */
  float correction[6];           /* 136 tz m, roll deg, pitch deg, tx m, ty m, yaw deg */
  double position[3];            /* 160 map <- vehicle at reference time (registered), ENU m */
  double orientation[4];         /* 184 quaternion w, x, y, z */
  int64_t t_deskew_ns;           /* 216 per-stage wall times of the core */
  int64_t t_map_ns;              /* 224 */
  int64_t t_roi_ns;              /* 232 */
  int64_t t_registration_ns;     /* 240 */
  int64_t t_background_ns;       /* 248 */
  int64_t t_fallback_ns;         /* 256 */
  int64_t t_total_ns;            /* 264 segment() total */
  int64_t t_queue_ns;            /* 272 frame complete -> core took it */
  int64_t t_nav_wait_ns;         /* 280 core waited this long for nav to cover the frame */
  int64_t t_handoff_ns;          /* 288 core done -> publisher started */
  uint8_t reserved[PITSEG_SHM_META_SIZE - 296];
} pitseg_slot_meta;
PITSEG_WIRE_ASSERT(sizeof(pitseg_slot_meta) == PITSEG_SHM_META_SIZE, "slot meta is 512 bytes");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, frame_sequence) == 8, "meta layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, flags) == 80, "meta layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, fallback_reason) == 120, "meta layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, frames_skipped_before) == 128, "meta layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, position) == 160, "meta layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, t_deskew_ns) == 216, "meta layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_slot_meta, t_handoff_ns) == 288, "meta layout");

/* ---------------------------------------------------------------------------------------------
 * UDP: per frame, LABELS datagrams carrying consecutive label bytes keyed by (frame_sequence,
 * first_point), then one FRAME_END datagram (the frame-complete marker: how many LABELS
 * datagrams were sent, their CRC, the frame's metadata). STATUS datagrams carry pitseg_status
 * once per status interval. Every datagram is below PITSEG_UDP_MAX_DATAGRAM bytes of UDP payload
 * (no IP fragmentation on a 1500-byte MTU). */
#define PITSEG_UDP_MAGIC 0x55475350u /* bytes 'P' 'S' 'G' 'U' */
#define PITSEG_UDP_VERSION 1u
#define PITSEG_UDP_MAX_DATAGRAM 1400u /* exclusive bound */
#define PITSEG_UDP_DEFAULT_DATAGRAM 1392u
#define PITSEG_UDP_DEFAULT_PORT 7700u

#define PITSEG_UDP_LABELS    1u
#define PITSEG_UDP_FRAME_END 2u
#define PITSEG_UDP_STATUS    3u

typedef struct pitseg_udp_header {
  uint32_t magic;                /*  0 PITSEG_UDP_MAGIC */
  uint8_t version;               /*  4 PITSEG_UDP_VERSION */
  uint8_t type;                  /*  5 PITSEG_UDP_LABELS / FRAME_END / STATUS */
  uint16_t header_size;          /*  6 sizeof(pitseg_udp_header) = 32 */
  uint64_t writer_epoch;         /*  8 as in shared memory: a daemon restart changes it */
  uint64_t frame_sequence;       /* 16 the frame's number (STATUS: frames published so far) */
  uint32_t datagram_index;       /* 24 LABELS: 0-based within the frame; FRAME_END: count of LABELS */
  uint16_t payload_size;         /* 28 bytes after this header */
  uint16_t reserved;             /* 30 zero */
} pitseg_udp_header;
PITSEG_WIRE_ASSERT(sizeof(pitseg_udp_header) == 32, "udp header is 32 bytes");
PITSEG_WIRE_ASSERT(offsetof(pitseg_udp_header, writer_epoch) == 8, "udp header layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_udp_header, payload_size) == 28, "udp header layout");

/* LABELS payload: this, then point_count label bytes for points first_point .. + point_count. */
typedef struct pitseg_udp_labels {
  uint32_t first_point;          /*  0 index of the first label in this datagram */
  uint32_t point_count;          /*  4 labels that follow */
} pitseg_udp_labels;
PITSEG_WIRE_ASSERT(sizeof(pitseg_udp_labels) == 8, "labels prefix is 8 bytes");

/* FRAME_END payload (the frame-complete marker). 96 bytes. */
typedef struct pitseg_udp_frame_end {
  uint32_t total_points;         /*  0 labels in the frame */
  uint32_t label_datagrams;      /*  4 LABELS datagrams sent for it */
  uint32_t labels_crc32;         /*  8 CRC-32 (IEEE 802.3, as zlib) of all label bytes in order */
  uint32_t flags;                /* 12 PITSEG_FLAG_* */
  int64_t stamp_utc_us;          /* 16 */
  int64_t host_last_real_ns;     /* 24 */
  int64_t publish_real_ns;       /* 32 */
  uint32_t valid_points;         /* 40 */
  uint32_t ground;               /* 44 */
  uint32_t nonground;            /* 48 */
  uint32_t unclassified;         /* 52 */
  uint32_t in_roi;               /* 56 */
  uint32_t fallback_points;      /* 60 */
  uint8_t fallback_reason;       /* 64 as pitseg_slot_meta */
  uint8_t registration_status;   /* 65 */
  uint8_t pose_status;           /* 66 */
  uint8_t nav_fix;               /* 67 */
  uint32_t frames_skipped_before;/* 68 */
  float position[3];             /* 72 map <- vehicle, ENU m (float: consumers' convenience) */
  float yaw_deg;                 /* 84 heading of the vehicle +x axis, counter-clockwise from east */
  uint64_t publish_index;        /* 88 */
} pitseg_udp_frame_end;
PITSEG_WIRE_ASSERT(sizeof(pitseg_udp_frame_end) == 96, "frame end is 96 bytes");
PITSEG_WIRE_ASSERT(offsetof(pitseg_udp_frame_end, fallback_reason) == 64, "frame end layout");
PITSEG_WIRE_ASSERT(offsetof(pitseg_udp_frame_end, publish_index) == 88, "frame end layout");
PITSEG_WIRE_ASSERT(sizeof(pitseg_udp_header) + sizeof(pitseg_udp_frame_end) < PITSEG_UDP_MAX_DATAGRAM,
                   "frame end fits a datagram");
PITSEG_WIRE_ASSERT(sizeof(pitseg_udp_header) + sizeof(pitseg_status) < PITSEG_UDP_MAX_DATAGRAM,
                   "status fits a datagram");
PITSEG_WIRE_ASSERT(PITSEG_UDP_DEFAULT_DATAGRAM < PITSEG_UDP_MAX_DATAGRAM, "default below the bound");

#ifdef __cplusplus
}
#endif

#endif /* PITSEG_DRIVERS_PUBLISH_WIRE_H */
