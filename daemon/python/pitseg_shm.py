#!/usr/bin/env python3
"""Read pitsegd's shared-memory output with the Python standard library only.

The layout is drivers/include/pitseg/drivers/publish/wire.h (docs/outputs.md): a 4096-byte
header, then slot_count slots, each a 512-byte metadata block followed by the per-point arrays
at the offsets the header gives. Each slot has a seqlock: its first uint32 is odd while pitsegd
writes it; a copy is good only when that counter was even and unchanged across the copy.

    import pitseg_shm
    r = pitseg_shm.Reader("/pitseg")
    status, frame = r.read_latest()      # frame: dict of metadata + "labels" (bytes)
    if status == pitseg_shm.OK: ...

Command line: python3 pitseg_shm.py [--name /pitseg] [--duration 5] [--json]
"""

import argparse
import json
import mmap
import os
import struct
import sys
import time

OK = "OK"
NO_NEW_FRAME = "NO_NEW_FRAME"
STALE = "STALE"
WRITER_RESTARTED = "WRITER_RESTARTED"
NOT_AVAILABLE = "NOT_AVAILABLE"
TORN = "TORN"

SHM_MAGIC = 0x4D475350
SHM_VERSION = 1
HEADER_SIZE = 4096
META_SIZE = 512
WRITER_RUNNING, WRITER_STOPPED, WRITER_ABANDONED = 1, 2, 3
NO_SLOT = 0xFFFFFFFF

FLAGS = [
    (1 << 0, "NO_NAV"), (1 << 1, "NO_RTK"), (1 << 2, "NO_MAP"), (1 << 3, "REGISTRATION_FAILED"),
    (1 << 4, "SENSOR_SILENT"), (1 << 5, "FALLBACK"), (1 << 6, "LOW_COVERAGE"),
    (1 << 7, "FRAME_INCOMPLETE"), (1 << 8, "NAV_LATE"), (1 << 9, "MAP_ERROR"),
    (1 << 10, "DEADLINE_MISS"), (1 << 11, "FRAMES_LOST"), (1 << 12, "NAV_SILENT"),
    (1 << 13, "INPUT_ENDED"), (1 << 14, "STOPPING"),
]

# pitseg_shm_header up to the status block (offsets 0..127).
HEADER = struct.Struct("<IHHIIIIQQIIIIIIQqqIIQqII8x")
# pitseg_status (256 bytes).
STATUS = struct.Struct("<qqII12Q7fB3xII96x")
STATUS_FIELDS = ["update_mono_ns", "update_real_ns", "flags", "mode", "frames_received",
                 "frames_published", "frames_skipped", "frames_dropped", "deadline_misses",
                 "packets_received", "packets_missing", "packets_rejected", "nav_samples",
                 "nav_rejected", "frames_fallback", "output_errors", "frame_rate_hz",
                 "publish_rate_hz", "nav_rate_hz", "latency_p50_ms", "latency_p99_ms",
                 "latency_max_ms", "core_p99_ms", "nav_fix", "tiles_loaded", "reserved1"]
# pitseg_slot_meta up to t_handoff_ns (296 bytes).
META = struct.Struct("<IIQQ7q10I8BIf6f3d4d10q")
META_FIELDS = ["seq", "point_count", "frame_sequence", "publish_index", "stamp_utc_us",
               "last_point_utc_us", "reference_utc_us", "host_first_real_ns", "host_last_real_ns",
               "publish_real_ns", "publish_mono_ns", "flags", "valid_points", "ground", "nonground",
               "unclassified", "in_roi", "fallback_points", "packets_expected", "packets_received",
               "packets_missing", "fallback_reason", "registration_status", "pose_status",
               "nav_fix", "return_mode", "stage1_ok", "stage2_ok", "reserved0",
               "frames_skipped_before", "registration_rms_m", "correction", "position",
               "orientation", "t_deskew_ns", "t_map_ns", "t_roi_ns", "t_registration_ns",
               "t_background_ns", "t_fallback_ns", "t_total_ns", "t_queue_ns", "t_nav_wait_ns",
               "t_handoff_ns"]
assert HEADER.size == 128 and STATUS.size == 256 and META.size == 296


def flag_names(flags):
    return [name for bit, name in FLAGS if flags & bit] or ["ok"]


def _unpack_meta(buf):
    v = list(META.unpack_from(buf, 0))
    out = {}
    i = 0
    for name in META_FIELDS:
        n = {"correction": 6, "position": 3, "orientation": 4}.get(name, 1)
        out[name] = v[i] if n == 1 else tuple(v[i:i + n])
        i += n
    return out


def _mono_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


class Reader:
    """Attaches read-only to /dev/shm/<name>; never blocks or writes the segment."""

    def __init__(self, name="/pitseg", stale_after_s=0.5):
        self.name = name
        self.path = "/dev/shm/" + name.lstrip("/")
        self.stale_ns = int(stale_after_s * 1e9)
        self.map = None
        self.ino = None
        self.epoch = 0
        self.last_index = None
        self.missed = 0
        self.retries = 0

    def close(self):
        if self.map is not None:
            self.map.close()
            self.map = None

    def _attach(self):
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return False
        try:
            st = os.fstat(fd)
            if st.st_size < HEADER_SIZE:
                return False
            m = mmap.mmap(fd, st.st_size, mmap.MAP_SHARED, mmap.PROT_READ)
        finally:
            os.close(fd)
        h = self._header(m)
        if h["magic"] != SHM_MAGIC or h["version"] != SHM_VERSION or h["total_size"] > len(m):
            m.close()
            return False
        self.close()
        self.map, self.ino, self.epoch, self.last_index = m, st.st_ino, h["writer_epoch"], None
        return True

    @staticmethod
    def _header(m):
        names = ["magic", "version", "reserved0", "header_size", "slot_count", "max_points",
                 "meta_size", "slot_stride", "total_size", "labels_offset", "x_offset", "y_offset",
                 "z_offset", "intensity_offset", "time_offset", "writer_epoch", "writer_pid",
                 "writer_start_real_ns", "writer_state", "latest_slot", "frames_written",
                 "heartbeat_mono_ns", "status_seq", "reserved1"]
        return dict(zip(names, HEADER.unpack_from(m, 0)))

    def _name_moved(self):
        try:
            return os.stat(self.path).st_ino != self.ino
        except OSError:
            return False

    def _check(self):
        if self.map is None:
            seen = self.epoch
            if not self._attach():
                return NOT_AVAILABLE, None
            if seen and self.epoch != seen:
                return WRITER_RESTARTED, None
        h = self._header(self.map)
        if h["writer_state"] == WRITER_ABANDONED:
            old = self.epoch
            self.close()
            if self._attach() and self.epoch != old:
                return WRITER_RESTARTED, None
            return NOT_AVAILABLE, None
        unread = h["frames_written"] > 0 and (self.last_index is None or h["frames_written"] > self.last_index + 1)
        if h["writer_state"] == WRITER_STOPPED and unread:
            return OK, h
        if h["writer_state"] != WRITER_RUNNING or _mono_ns() - h["heartbeat_mono_ns"] > self.stale_ns:
            if self._name_moved():
                old = self.epoch
                self.close()
                if self._attach() and self.epoch != old:
                    return WRITER_RESTARTED, None
            return STALE, h
        return OK, h

    def read_status(self):
        """(status, dict) with the daemon's status block."""
        s, h = self._check()
        if s not in (OK, STALE):
            return s, None
        for _ in range(64):
            before = struct.unpack_from("<I", self.map, 112)[0]
            if before & 1:
                continue
            raw = self.map[128:128 + STATUS.size]
            if struct.unpack_from("<I", self.map, 112)[0] == before:
                return s, dict(zip(STATUS_FIELDS, STATUS.unpack(raw)))
        return TORN, None

    def read_latest(self, with_points=False):
        """(status, frame). frame has the metadata fields, "labels" (bytes, one per point) and,
        with_points, "x", "y", "z" (bytes of float32) and "intensity" (bytes)."""
        s, h = self._check()
        if s != OK:
            return s, None
        written = h["frames_written"]
        if written == 0 or (self.last_index is not None and written == self.last_index + 1):
            return NO_NEW_FRAME, None
        for _ in range(4):
            k = struct.unpack_from("<I", self.map, 92)[0]
            if k >= h["slot_count"]:
                return NO_NEW_FRAME, None
            base = h["header_size"] + k * h["slot_stride"]
            before = struct.unpack_from("<I", self.map, base)[0]
            if before & 1:
                self.retries += 1
                continue
            meta = _unpack_meta(self.map[base:base + META.size])
            n = meta["point_count"]
            if n > h["max_points"]:
                self.retries += 1
                continue
            lo = base + h["labels_offset"]
            frame = dict(meta)
            frame["labels"] = self.map[lo:lo + n]
            if with_points:
                for key in ("x", "y", "z"):
                    o = base + h[key + "_offset"]
                    frame[key] = self.map[o:o + 4 * n]
                o = base + h["intensity_offset"]
                frame["intensity"] = self.map[o:o + n]
            if struct.unpack_from("<I", self.map, base)[0] != before:
                self.retries += 1
                continue
            if self.last_index is not None:
                if meta["publish_index"] <= self.last_index:
                    return NO_NEW_FRAME, None
                self.missed += meta["publish_index"] - self.last_index - 1
            self.last_index = meta["publish_index"]
            return OK, frame
        return TORN, None


def main():
    ap = argparse.ArgumentParser(description="Print frames from pitsegd's shared memory.")
    ap.add_argument("--name", default="/pitseg")
    ap.add_argument("--duration", type=float, default=5.0, help="seconds to read")
    ap.add_argument("--json", action="store_true", help="one JSON object per frame (no labels)")
    ap.add_argument("--stale-s", type=float, default=0.5)
    args = ap.parse_args()
    r = Reader(args.name, args.stale_s)
    t0 = time.monotonic()
    frames = 0
    last_state = None
    while time.monotonic() - t0 < args.duration:
        s, f = r.read_latest()
        if s == OK:
            frames += 1
            labels = f.pop("labels")
            counts = [0, 0, 0, 0]
            for b in labels:
                counts[b & 3] += 1
            f["class_counts"] = counts
            f["flag_names"] = flag_names(f["flags"])
            if args.json:
                print(json.dumps(f), flush=True)
            else:
                valid = max(1, f["valid_points"])
                print("frame %6d  points %6d  ground %5.1f%%  non-ground %5.1f%%  flags %s" % (
                    f["frame_sequence"], f["point_count"], 100.0 * counts[1] / valid,
                    100.0 * counts[2] / valid, ",".join(f["flag_names"])), flush=True)
        elif s == NO_NEW_FRAME:
            time.sleep(0.002)
        else:
            if s != last_state:
                print("# " + s, file=sys.stderr, flush=True)
            time.sleep(0.02)
        if s != NO_NEW_FRAME:
            last_state = s
    st, status = r.read_status()
    summary = {"frames": frames, "missed": r.missed, "retries": r.retries, "last_state": last_state}
    if status is not None:
        summary["daemon_frames_published"] = status["frames_published"]
        summary["daemon_flags"] = flag_names(status["flags"])
    print(("# " if not args.json else "") + json.dumps(summary), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
