#include "bench/bench.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "common/label_io.hpp"
#include "common/progress.hpp"
#include "common/recording.hpp"
#include "pitseg/config/map_files.hpp"
#include "pitseg/drivers/publish/flag_names.hpp"

namespace pitseg::bench {
namespace {

namespace fs = std::filesystem;

constexpr std::uint32_t kIgnoredFlags = PITSEG_FLAG_INPUT_ENDED | PITSEG_FLAG_STOPPING;
constexpr double kBaselineS = 3.0;
constexpr double kGraceS = 5.0;
constexpr double kRecoveryBoundS = 3.0;

double to_t(std::int64_t mono_ns, std::int64_t start_mono_ns) {
  return static_cast<double>(mono_ns - start_mono_ns) * 1e-9;
}

// One number into a short format; the formats are all literals of this file.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
#pragma GCC diagnostic pop

std::string expected_text(FaultKind k) {
  switch (k) {
    case FaultKind::kLoss: return "packets missing counted, frames FRAME_INCOMPLETE but published; clean within 3 s";
    case FaultKind::kReorder: return "frames still published (late packets counted if rejected); clean within 3 s";
    case FaultKind::kDuplicate: return "duplicates rejected or ignored, frames still published; clean within 3 s";
    case FaultKind::kCorrupt: return "bad headers rejected and counted, no crash; clean within 3 s";
    case FaultKind::kLidarSilent: return "SENSOR_SILENT while silent, heartbeat continues, clean within 3 s";
    case FaultKind::kClockJump: return "frames off the nav timeline flagged (NO_NAV/FALLBACK/NAV_LATE); clean within 3 s";
    case FaultKind::kNavDropout: return "NAV_SILENT, frames extrapolated or fallback and flagged; clean within 3 s";
    case FaultKind::kNavDegrade: return "NO_RTK, frames fall back (FALLBACK); clean within 3 s";
    case FaultKind::kNavJump: return "registration absorbs the offset or fails visibly (no silent R_TP/R_FP loss > 5 pts); clean within 3 s";
    case FaultKind::kConsumerStop: return "daemon unaffected: keeps publishing (>= 80 % of frames sent), drops nothing; reader resumes";
    case FaultKind::kTileMissing: return "MAP_ERROR or NO_MAP where the tile is missing, no crash";
  }
  return "";
}

// A copy of the map with the tile under the route at f.at_s removed (the route from truth/poses.csv).
fs::path map_without_tile(const fs::path& map, const fs::path& recording, const FaultSpec& f, const fs::path& into,
                          std::string& note) {
  const fs::path poses = recording / "truth" / "poses.csv";
  if (!fs::exists(poses)) throw std::runtime_error("tile-missing needs " + poses.string() + " (the route)");
  const std::vector<core::PoseSample> route = tools::load_pose_csv(poses.string());
  if (route.empty()) throw std::runtime_error(poses.string() + ": no poses");
  const std::vector<tools::FrameRecord> frames = tools::read_frames_csv(recording / "truth" / "frames.csv");
  const std::int64_t t0 = frames.empty() ? route.front().utc_us : frames.front().stamp_utc_us;
  const std::int64_t want = t0 + static_cast<std::int64_t>(f.at_s * 1e6);
  const auto it = std::lower_bound(route.begin(), route.end(), want,
                                   [](const core::PoseSample& p, std::int64_t t) { return p.utc_us < t; });
  const core::PoseSample& p = it == route.end() ? route.back() : *it;
  const config::MapFolderInfo info = config::load_map_info(map.string());
  const core::TileKey key = info.meta.tile_of(p.position.x(), p.position.y());
  fs::remove_all(into);
  fs::copy(map, into, fs::copy_options::recursive);
  const fs::path tile = config::tile_path(into.string(), key);
  const bool removed = fs::remove(tile);
  note = "tile-missing: removed tile (" + std::to_string(key.tx) + ", " + std::to_string(key.ty) + ") under the route at " +
         fmt("%.1f s", f.at_s) + fmt(" (vehicle at %.0f, ", p.position.x()) + fmt("%.0f m)", p.position.y()) +
         (removed ? "" : " - it was not in the map");
  return into;
}

// The last status before t (else the first) and the first at or after t (else the last).
const pitseg_status* status_before(const std::vector<StatusSample>& s, double t, std::int64_t start) {
  const pitseg_status* r = s.empty() ? nullptr : &s.front().status;
  for (const StatusSample& x : s) {
    if (to_t(x.seen_mono_ns, start) < t) r = &x.status;
  }
  return r;
}
const pitseg_status* status_after(const std::vector<StatusSample>& s, double t, std::int64_t start) {
  for (const StatusSample& x : s) {
    if (to_t(x.seen_mono_ns, start) >= t) return &x.status;
  }
  return s.empty() ? nullptr : &s.back().status;
}

double ms(std::int64_t ns) { return static_cast<double>(ns) * 1e-6; }

// Last packet sent -> labels in shm, ms; NaN for a frame not matched to what was sent.
double e2e_ms(const SeenFrame& f) {
  return f.matched && f.sent.last_sent_real_ns != 0 ? ms(f.publish_real_ns - f.sent.last_sent_real_ns)
                                                    : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

LatencyStats latency_stats(std::vector<double> ms) {
  LatencyStats s;
  s.n = ms.size();
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  auto pct = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(ms.size())));
    return ms[std::min(ms.size() - 1, k == 0 ? 0 : k - 1)];
  };
  s.p50 = pct(0.5);
  s.p90 = pct(0.9);
  s.p99 = pct(0.99);
  s.max = ms.back();
  double sum = 0.0;
  for (const double v : ms) sum += v;
  s.mean = sum / static_cast<double>(ms.size());
  return s;
}

std::string flag_words(std::uint32_t f) { return drivers::publish::flag_names(f, "-"); }

FaultResult analyse_fault(const FaultSpec& spec, double grace_end_s, const std::vector<SeenFrame>& frames,
                          const std::vector<StatusSample>& statuses, const std::vector<SentFrame>& sent,
                          std::int64_t start) {
  FaultResult r;
  r.spec = spec;
  r.expected = expected_text(spec.kind);
  FaultSpec w = spec;
  if (spec.kind == FaultKind::kTileMissing) {  // the whole run: the tile may be loaded ahead of the vehicle
    w.at_s = 0.0;
    w.for_s = grace_end_s;
  }
  const double a = w.at_s, e = w.end_s(), g = std::max(grace_end_s, e);
  // Baseline: what was seen in the few seconds before the fault.
  std::uint32_t base_status = 0, base_frame = 0;
  for (const StatusSample& s : statuses) {
    const double t = to_t(s.seen_mono_ns, start);
    if (t >= a - kBaselineS && t < a) base_status |= s.status.flags;
  }
  core::Confusion before, during;
  for (const SeenFrame& f : frames) {
    if (!f.matched) continue;
    const double t = f.sent.t_s;
    if (t >= a - kBaselineS && t < a) {
      base_frame |= f.flags;
      if (f.scored) before += f.roi;
    }
    if (t >= a && t < e && f.scored) during += f.roi;
  }
  if (before.total() > 0) {
    r.r_tp_before = before.r_tp();
    r.r_fp_before = before.r_fp();
  }
  if (during.total() > 0) {
    r.r_tp_window = during.r_tp();
    r.r_fp_window = during.r_fp();
  }
  // Flags in window + grace beyond the baseline; the last "dirty" time after the fault's end.
  double last_dirty = -1.0, first_clean_after = -1.0;
  double last_update_t = a;
  std::int64_t last_update_ns = 0;
  for (const StatusSample& s : statuses) {
    const double t = to_t(s.seen_mono_ns, start);
    if (t < a || t >= g) continue;
    const std::uint32_t extra = s.status.flags & ~base_status & ~kIgnoredFlags;
    r.status_flags |= extra;
    if (t >= e) {
      if (extra != 0) {
        last_dirty = t;
        first_clean_after = -1.0;
      } else if (first_clean_after < 0.0) {
        first_clean_after = t;
      }
    }
    if (last_update_ns != 0) {
      r.max_status_gap_s = std::max(r.max_status_gap_s, static_cast<double>(s.status.update_mono_ns - last_update_ns) * 1e-9);
    } else {
      r.max_status_gap_s = std::max(r.max_status_gap_s, t - last_update_t);
    }
    last_update_ns = s.status.update_mono_ns;
    last_update_t = t;
  }
  r.max_status_gap_s = std::max(r.max_status_gap_s, g - last_update_t);
  double frame_last_dirty = -1.0, frame_clean_after = -1.0;
  for (const SeenFrame& f : frames) {
    const double t = to_t(f.read_mono_ns, start);
    if (t < a || t >= g) continue;
    const std::uint32_t extra = f.flags & ~base_frame & ~kIgnoredFlags;
    r.frame_flags |= extra;
    if (t >= e) {
      if (extra != 0) {
        frame_last_dirty = t;
        frame_clean_after = -1.0;
      } else if (frame_clean_after < 0.0) {
        frame_clean_after = t;
      }
    }
  }
  if (first_clean_after >= 0.0 && frame_clean_after >= 0.0) {
    r.recovery_s = std::max(0.0, std::max(first_clean_after, frame_clean_after) - e);
  }
  (void)last_dirty;
  (void)frame_last_dirty;
  for (const SentFrame& s : sent) {
    if (s.t_s >= a && s.t_s < g) ++r.frames_sent;
  }
  const pitseg_status* s0 = status_before(statuses, a, start);
  const pitseg_status* s1 = status_after(statuses, g, start);
  const pitseg_status* se = status_after(statuses, e, start);
  if (s0 != nullptr && s1 != nullptr) {
    r.received = s1->frames_received - s0->frames_received;
    r.published = s1->frames_published - s0->frames_published;
    r.skipped = s1->frames_skipped - s0->frames_skipped;
    r.dropped = s1->frames_dropped - s0->frames_dropped;
    r.fallback = s1->frames_fallback - s0->frames_fallback;
    r.packets_missing = s1->packets_missing - s0->packets_missing;
    r.packets_rejected = s1->packets_rejected - s0->packets_rejected;
    r.nav_rejected = s1->nav_rejected - s0->nav_rejected;
    r.published_in_window = se->frames_published - s0->frames_published;
  }
  r.stalled = r.max_status_gap_s > 1.0;
  // Fault-specific criteria (the common ones, alive and accounted, are added by run_bench).
  std::vector<std::string> why;
  const std::uint32_t seen = r.status_flags | r.frame_flags;
  const bool recovered = r.recovery_s >= 0.0 && r.recovery_s <= kRecoveryBoundS;
  auto need_recovery = [&] {
    if (!recovered) {
      why.push_back(r.recovery_s < 0.0 ? "not clean within the grace period" : "recovery " + fmt("%.1f s > 3 s", r.recovery_s));
    }
  };
  if (r.stalled) why.push_back("heartbeat gap " + fmt("%.2f s", r.max_status_gap_s));
  const std::uint64_t sent_in_window = static_cast<std::uint64_t>(std::count_if(
      sent.begin(), sent.end(), [&](const SentFrame& s) { return s.t_s >= a && s.t_s < e; }));
  switch (spec.kind) {
    case FaultKind::kLoss:
      if (r.packets_missing == 0) why.push_back("no packets counted missing");
      need_recovery();
      break;
    case FaultKind::kReorder:
    case FaultKind::kDuplicate:
    case FaultKind::kCorrupt:
      if (r.published_in_window == 0) why.push_back("nothing published during the fault");
      need_recovery();
      break;
    default: break;
  }
  // A packet fault costs packets, not frames: no more than 5 % (+ 2 for the status sampling)
  // frames beyond those sent may appear.
  if (spec.kind == FaultKind::kLoss || spec.kind == FaultKind::kReorder || spec.kind == FaultKind::kDuplicate ||
      spec.kind == FaultKind::kCorrupt) {
    if (static_cast<double>(r.received) > 1.05 * static_cast<double>(r.frames_sent) + 2.0) {
      why.push_back(std::to_string(r.received) + " frames received for " + std::to_string(r.frames_sent) +
                    " sent (packets split frames)");
    }
  }
  switch (spec.kind) {
    case FaultKind::kLidarSilent:
      if ((r.status_flags & PITSEG_FLAG_SENSOR_SILENT) == 0) why.push_back("SENSOR_SILENT never shown");
      need_recovery();
      break;
    case FaultKind::kClockJump:
      if ((seen & (PITSEG_FLAG_NO_NAV | PITSEG_FLAG_FALLBACK | PITSEG_FLAG_NAV_LATE | PITSEG_FLAG_FRAME_INCOMPLETE)) == 0) {
        why.push_back("the jump left no flag");
      }
      need_recovery();
      break;
    case FaultKind::kNavDropout:
      if (spec.for_s >= 1.0 && (r.status_flags & PITSEG_FLAG_NAV_SILENT) == 0) why.push_back("NAV_SILENT never shown");
      need_recovery();
      break;
    case FaultKind::kNavDegrade:
      if (spec.fix != "float" && (seen & PITSEG_FLAG_NO_RTK) == 0) why.push_back("NO_RTK never shown");
      need_recovery();
      break;
    case FaultKind::kNavJump: {
      const bool visible = (seen & (PITSEG_FLAG_REGISTRATION_FAILED | PITSEG_FLAG_FALLBACK | PITSEG_FLAG_NO_NAV |
                                    PITSEG_FLAG_LOW_COVERAGE)) != 0;
      const bool quality_kept = r.r_tp_window < 0.0 || r.r_tp_before < 0.0 ||
                                (r.r_tp_window >= r.r_tp_before - 0.05 && r.r_fp_window <= r.r_fp_before + 0.05);
      if (!visible && !quality_kept) why.push_back("silent quality loss (no flag, R_TP/R_FP worse by > 5 pts)");
      need_recovery();
      break;
    }
    case FaultKind::kConsumerStop:
      if (static_cast<double>(r.published_in_window) < 0.8 * static_cast<double>(sent_in_window)) {
        why.push_back("published " + std::to_string(r.published_in_window) + " of " + std::to_string(sent_in_window) +
                      " frames sent while the reader paused");
      }
      if (r.dropped > 0) why.push_back(std::to_string(r.dropped) + " frames dropped");
      if (std::none_of(frames.begin(), frames.end(), [&](const SeenFrame& f) { return to_t(f.read_mono_ns, start) >= e; })) {
        why.push_back("the reader got nothing after resuming");
      }
      break;
    case FaultKind::kTileMissing:
      if ((seen & (PITSEG_FLAG_MAP_ERROR | PITSEG_FLAG_NO_MAP)) == 0) why.push_back("neither MAP_ERROR nor NO_MAP shown");
      break;
    default: break;
  }
  for (const std::string& s : why) r.why += (r.why.empty() ? "" : "; ") + s;
  r.pass = why.empty();
  std::string m = "flags " + flag_words(r.status_flags | r.frame_flags);
  m += "; frames sent " + std::to_string(r.frames_sent) + ", received " + std::to_string(r.received) + ", published " +
       std::to_string(r.published) + " (fallback " + std::to_string(r.fallback) + "), skipped " + std::to_string(r.skipped) +
       ", dropped " + std::to_string(r.dropped);
  m += "; packets missing " + std::to_string(r.packets_missing) + ", rejected " + std::to_string(r.packets_rejected);
  if (spec.kind != FaultKind::kTileMissing) {
    m += r.recovery_s >= 0.0 ? "; recovery " + fmt("%.2f s", r.recovery_s) : std::string("; not recovered in grace");
  }
  m += "; max heartbeat gap " + fmt("%.2f s", r.max_status_gap_s);
  if (r.r_tp_window >= 0.0 && r.r_tp_before >= 0.0) {
    m += "; R_TP " + fmt("%.3f", r.r_tp_before) + fmt(" -> %.3f", r.r_tp_window) + ", R_FP " + fmt("%.3f", r.r_fp_before) +
         fmt(" -> %.3f", r.r_fp_window);
  }
  r.measured = m;
  return r;
}

BenchReport run_bench(const BenchOptions& o) {
  BenchReport rep;
  rep.recording = o.recording.string();
  if (!fs::is_directory(o.recording) || !fs::exists(o.recording / "lidar.pcap")) {
    throw std::runtime_error(o.recording.string() + ": not a recording folder (no lidar.pcap)");
  }
  if (!o.out.empty()) fs::create_directories(o.out);
  std::string nav = o.nav;
  if (nav == "auto") nav = fs::exists(o.recording / "nav.gpchc") ? "serial" : fs::exists(o.recording / "nav.candump.log") ? "can" : "none";
  if (nav != "serial" && nav != "can" && nav != "none") throw std::runtime_error("--nav: serial, can, none or auto");

  // A fresh name per spawned run: a reader must never mistake a previous daemon's segment for this one's.
  static std::atomic<int> runs{0};
  const std::string shm = !o.shm.empty() ? o.shm
                          : o.attach     ? "/pitseg"
                                         : "/pitseg_bench_" + std::to_string(getpid()) + "_" + std::to_string(runs++);
  rep.shm = shm;
  std::unique_ptr<Pty> pty;
  if (nav == "serial") pty = std::make_unique<Pty>();
  std::uint16_t msop = o.msop_port, difop = o.difop_port, canp = o.cannelloni_port;
  if (o.attach) {
    if (msop == 0) msop = 6699;
    if (difop == 0) difop = 7788;
    if (canp == 0) canp = 20000;
  } else {
    if (msop == 0) msop = free_udp_port();
    if (difop == 0) difop = free_udp_port();
    if (canp == 0 && nav == "can") canp = free_udp_port();
  }
  if (pty && !o.pty_link.empty()) {
    fs::remove(o.pty_link);
    fs::create_symlink(pty->slave_path(), o.pty_link);
  }
  rep.nav = nav == "serial" ? "serial, pty " + pty->slave_path() : nav == "can" ? "cannelloni, port " + std::to_string(canp) : "none";

  // The daemon: spawned with the bench's addresses, or already running.
  ChildProcess child;
  pid_t pid = o.pid;
  fs::path map = o.map;
  fs::path scratch;
  for (const FaultSpec& f : o.faults) {
    if (f.kind != FaultKind::kTileMissing) continue;
    if (o.attach) {
      rep.notes.push_back("tile-missing needs a spawned daemon: skipped");
      continue;
    }
    if (map.empty()) throw std::runtime_error("tile-missing needs --map");
    scratch = (o.out.empty() ? fs::temp_directory_path() / ("pitseg_bench_" + std::to_string(getpid())) : o.out) / "map_without_tile";
    std::string note;
    map = map_without_tile(o.map, o.recording, f, scratch, note);
    rep.notes.push_back(note);
  }
  if (!o.attach) {
    std::vector<std::string> argv = {o.daemon.empty() ? find_pitsegd() : o.daemon};
    auto set = [&](const std::string& kv) {
      argv.push_back("--set");
      argv.push_back(kv);
    };
    set("mode=bench");
    if (fs::exists(o.recording / "rig.yaml")) set("rig=" + (o.recording / "rig.yaml").string());
    if (!map.empty()) set("map=" + map.string());
    set("lidar.bind_address=127.0.0.1");
    set("lidar.msop_port=" + std::to_string(msop));
    set("lidar.difop_port=" + std::to_string(difop));
    if (nav == "serial") {
      set("nav.source=serial");
      set("nav.device=" + pty->slave_path());
    } else if (nav == "can") {
      set("nav.source=cannelloni");
      set("nav.cannelloni_bind=127.0.0.1");
      set("nav.cannelloni_port=" + std::to_string(canp));
    } else {
      set("nav.source=none");
    }
    set("output.shm.name=" + shm);
    set("output.udp.enabled=false");
    set("output.status_interval_ms=" + std::to_string(o.status_interval_ms));
    for (const std::string& s : o.sets) set(s);
    for (const std::string& a : argv) rep.daemon += (rep.daemon.empty() ? "" : " ") + a;
    const fs::path log = o.out.empty() ? fs::path("/dev/null") : o.out / "pitsegd.log";
    child.start(argv, log.string());
    pid = child.pid();
  } else {
    rep.daemon = "attached (pid " + (pid > 0 ? std::to_string(pid) : std::string("unknown")) + ")";
  }

  FrameLog log;
  MonitorConfig mc;
  mc.shm_name = shm;
  mc.log = &log;
  mc.faults = o.faults;
  if (fs::exists(o.recording / "truth" / "frames.csv")) mc.truth = o.recording / "truth";
  Monitor mon(mc);
  mon.start();
  const auto t_start = std::chrono::steady_clock::now();
  while (!mon.latest_status().has_value()) {
    if (!o.attach && !child.alive()) {
      mon.stop();
      throw std::runtime_error("pitsegd exited before it published a status (" + child.exit_text() + ")" +
                               (o.out.empty() ? std::string() : "; see " + (o.out / "pitsegd.log").string()));
    }
    if (std::chrono::steady_clock::now() - t_start > std::chrono::duration<double>(o.startup_timeout_s)) {
      mon.stop();
      throw std::runtime_error("no status from the daemon in shared memory " + shm + " within " + fmt("%.0f s", o.startup_timeout_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  // /proc sampling and a liveness watch while playing.
  std::atomic<bool> stop_feed{false}, stop_sampler{false};
  std::atomic<bool> died{false};
  std::vector<ProcSample> samples;
  std::mutex samples_m;
  std::thread sampler([&] {
    while (!stop_sampler.load()) {
      if (pid > 0) {
        ProcSample s;
        if (read_proc(pid, s)) {
          const std::lock_guard<std::mutex> lock(samples_m);
          samples.push_back(s);
        } else {
          died.store(true);
          stop_feed.store(true);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });

  FeedConfig fc;
  fc.recording = o.recording;
  fc.address = o.address;
  fc.msop_port = msop;
  fc.difop_port = difop;
  fc.pty = pty.get();
  if (nav == "can") fc.cannelloni_port = canp;
  fc.speed = o.speed;
  fc.duration_s = o.duration_s;
  fc.faults = o.faults;
  fc.seed = o.seed;
  fc.log = &log;
  const double total_s = o.duration_s > 0.0 ? o.duration_s : recording_span_s(o.recording) / o.speed;
  tools::ProgressBar bar("bench", static_cast<std::uint64_t>(std::max(1.0, total_s * 10.0)), o.progress);
  fc.progress = [&](double t) { bar.update(static_cast<std::uint64_t>(t * 10.0)); };
  const std::int64_t play_start_mono = mono_now_ns();
  rep.feed = feed_recording(fc, &stop_feed);
  bar.finish();
  const auto settle_until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.settle_s);
  while (std::chrono::steady_clock::now() < settle_until && !died.load()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::int64_t end_mono = mono_now_ns();
  stop_sampler.store(true);
  sampler.join();
  mon.stop();
  if (died.load()) rep.alive = false;
  if (!o.attach) {
    if (!child.alive()) rep.alive = false;
    rep.exit_text = child.stop();
    ::shm_unlink(shm.c_str());  // gone already after a clean stop; not after a crash
  }
  if (!scratch.empty() && o.out.empty()) fs::remove_all(scratch.parent_path());

  // Analysis.
  const std::int64_t start = log.start_mono_ns.load() != 0 ? log.start_mono_ns.load() : play_start_mono;
  const std::vector<SentFrame> sent = log.frames();
  rep.frames_seen = mon.frames.size();
  std::vector<double> consumer_ms, daemon_ms;
  for (const SeenFrame& f : mon.frames) {
    rep.frame_flags_seen |= f.flags;
    if (f.host_last_real_ns > 0) daemon_ms.push_back(static_cast<double>(f.publish_real_ns - f.host_last_real_ns) * 1e-6);
    if (!f.matched || f.sent.last_sent_real_ns == 0) continue;
    ++rep.frames_matched;
    rep.e2e_ms.push_back(e2e_ms(f));
    consumer_ms.push_back(static_cast<double>(f.read_real_ns - f.sent.last_sent_real_ns) * 1e-6);
    if (f.scored) {
      ++rep.scored_frames;
      rep.roi += f.roi;
      rep.all += f.all;
    }
  }
  rep.e2e = latency_stats(rep.e2e_ms);
  {
    auto add = [&](LatencyBreakdown& b, const SeenFrame& f, double e2e) {
      ++b.n;
      b.fallback_frames += f.fallback_reason != 0 ? 1U : 0U;
      b.e2e += e2e;
      b.queue += ms(f.t_queue_ns);
      b.nav_wait += ms(f.t_nav_wait_ns);
      b.segment += ms(f.t_total_ns);
      b.deskew += ms(f.t_deskew_ns);
      b.map += ms(f.t_map_ns);
      b.roi += ms(f.t_roi_ns);
      b.registration += ms(f.t_registration_ns);
      b.background += ms(f.t_background_ns);
      b.fallback += ms(f.t_fallback_ns);
      b.handoff += ms(f.t_handoff_ns);
    };
    for (const SeenFrame& f : mon.frames) {
      const double e2e = e2e_ms(f);
      if (std::isnan(e2e)) continue;
      if (e2e <= rep.e2e.p50) add(rep.typical, f, e2e);
      if (e2e >= rep.e2e.p99) add(rep.slowest, f, e2e);
    }
    for (LatencyBreakdown* b : {&rep.typical, &rep.slowest}) {
      if (b->n == 0) continue;
      const double n = static_cast<double>(b->n);
      for (double* v : {&b->e2e, &b->queue, &b->nav_wait, &b->segment, &b->deskew, &b->map, &b->roi,
                        &b->registration, &b->background, &b->fallback, &b->handoff}) {
        *v /= n;
      }
      b->other = b->e2e - b->queue - b->nav_wait - b->segment - b->handoff;
    }
  }
  rep.consumer = latency_stats(consumer_ms);
  rep.in_daemon = latency_stats(daemon_ms);
  rep.truth_frames = mon.truth_frames;
  rep.stale_reads = mon.stale_reads;
  rep.reader_missed = mon.reader_missed;
  rep.writer_restarts = mon.writer_restarts;
  if (!mon.statuses.empty()) {
    rep.have_status = true;
    rep.final_status = mon.statuses.back().status;
    const pitseg_status& s = rep.final_status;
    rep.accounted = s.frames_received == s.frames_published + s.frames_skipped + s.frames_dropped;
    rep.frames_not_received = static_cast<std::int64_t>(rep.feed.frames) - static_cast<std::int64_t>(s.frames_received);
    for (std::size_t i = 0; i < mon.statuses.size(); ++i) {
      rep.status_flags_seen |= mon.statuses[i].status.flags;
      if (i > 0) {
        rep.max_status_gap_s = std::max(
            rep.max_status_gap_s,
            static_cast<double>(mon.statuses[i].status.update_mono_ns - mon.statuses[i - 1].status.update_mono_ns) * 1e-9);
      }
    }
    rep.max_status_gap_s = std::max(rep.max_status_gap_s, static_cast<double>(end_mono - mon.statuses.back().seen_mono_ns) * 1e-9);
  }
  if (!samples.empty()) {
    rep.proc_start = samples.front();
    for (const ProcSample& s : samples) {
      if (s.mono_ns <= play_start_mono) rep.proc_start = s;
      rep.rss_max_kb = std::max(rep.rss_max_kb, s.rss_kb);
    }
    rep.proc_end = samples.back();
    const double wall = static_cast<double>(rep.proc_end.mono_ns - rep.proc_start.mono_ns) * 1e-9;
    if (wall > 0.5) rep.cpu_percent = 100.0 * (rep.proc_end.cpu_s - rep.proc_start.cpu_s) / wall;
  }
  rep.wall_s = static_cast<double>(end_mono - play_start_mono) * 1e-9;
  const double horizon = rep.feed.played_s;  // after the last packet SENSOR_SILENT is expected, not a fault
  for (std::size_t i = 0; i < o.faults.size(); ++i) {
    const FaultSpec& f = o.faults[i];
    if (o.attach && f.kind == FaultKind::kTileMissing) continue;
    double grace_end = std::min(horizon, f.end_s() + kGraceS);
    for (const FaultSpec& other : o.faults) {
      if (other.at_s > f.at_s && other.kind != FaultKind::kTileMissing) grace_end = std::min(grace_end, other.at_s);
    }
    if (f.kind == FaultKind::kTileMissing) grace_end = horizon;
    FaultResult fr = analyse_fault(f, grace_end, mon.frames, mon.statuses, sent, start);
    std::vector<std::string> common;
    if (!rep.alive) common.emplace_back("daemon died");
    if (!rep.accounted) common.emplace_back("frames not accounted (received != published + skipped + dropped)");
    for (const std::string& c : common) fr.why += (fr.why.empty() ? "" : "; ") + c;
    if (!common.empty()) fr.pass = false;
    rep.faults.push_back(std::move(fr));
  }
  if (o.faults.size() > 1) rep.notes.emplace_back("several faults: each is judged up to the next one's start (overlaps blur it)");
  if (!o.out.empty()) {
    write_latency_png(o.out / "latency.png", rep.e2e_ms, "pitseg bench: last packet sent -> labels in shm");
    write_report_json(o.out / "report.json", rep);
    write_frames_csv(o.out / "frames.csv", mon.frames);
  }
  return rep;
}

namespace {

void json_str(std::FILE* f, const std::string& s) {
  std::fputc('"', f);
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      std::fputc('\\', f);
      std::fputc(c, f);
    } else if (static_cast<unsigned char>(c) < 0x20) {
      std::fprintf(f, "\\u%04x", static_cast<unsigned>(c));
    } else {
      std::fputc(c, f);
    }
  }
  std::fputc('"', f);
}

void json_num(std::FILE* f, double v) {
  if (std::isfinite(v)) {
    std::fprintf(f, "%.6g", v);
  } else {
    std::fputs("null", f);
  }
}

void json_lat(std::FILE* f, const char* name, const LatencyStats& s) {
  std::fprintf(f, "  \"%s\": {\"n\": %llu, \"p50_ms\": ", name, static_cast<unsigned long long>(s.n));
  json_num(f, s.p50);
  std::fputs(", \"p90_ms\": ", f);
  json_num(f, s.p90);
  std::fputs(", \"p99_ms\": ", f);
  json_num(f, s.p99);
  std::fputs(", \"max_ms\": ", f);
  json_num(f, s.max);
  std::fputs(", \"mean_ms\": ", f);
  json_num(f, s.mean);
  std::fputs("},\n", f);
}

}  // namespace

void write_frames_csv(const fs::path& path, const std::vector<SeenFrame>& frames) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + path.string());
  std::fputs("pass,frame,e2e_ms,in_daemon_ms,queue_ms,nav_wait_ms,segment_ms,deskew_ms,map_ms,roi_ms,"
             "registration_ms,background_ms,fallback_ms,handoff_ms,fallback_reason,flags\n", f);
  for (const SeenFrame& s : frames) {
    std::fprintf(f, "%u,%llu,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%u,0x%x\n",
                 s.matched ? s.sent.loop : 0U, static_cast<unsigned long long>(s.frame_sequence), e2e_ms(s),
                 s.host_last_real_ns > 0 ? ms(s.publish_real_ns - s.host_last_real_ns)
                                         : std::numeric_limits<double>::quiet_NaN(),
                 ms(s.t_queue_ns), ms(s.t_nav_wait_ns), ms(s.t_total_ns),
                 ms(s.t_deskew_ns), ms(s.t_map_ns), ms(s.t_roi_ns), ms(s.t_registration_ns),
                 ms(s.t_background_ns), ms(s.t_fallback_ns), ms(s.t_handoff_ns),
                 static_cast<unsigned>(s.fallback_reason), s.flags);
  }
  std::fclose(f);
}

void write_report_json(const fs::path& path, const BenchReport& r) {
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path.string() + ": cannot write");
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fputs("{\n  \"recording\": ", f);
  json_str(f, r.recording);
  std::fputs(",\n  \"daemon\": ", f);
  json_str(f, r.daemon);
  std::fputs(",\n  \"nav\": ", f);
  json_str(f, r.nav);
  std::fprintf(f, ",\n  \"played_s\": %.3f, \"loops\": %u, \"frames_sent\": %llu, \"datagrams_sent\": %llu, \"nav_items_sent\": %llu,\n",
               r.feed.played_s, r.feed.loops, u(r.feed.frames), u(r.feed.datagrams), u(r.feed.nav_items));
  std::fprintf(f, "  \"frames_seen\": %llu, \"frames_matched\": %llu,\n", u(r.frames_seen), u(r.frames_matched));
  json_lat(f, "latency_e2e", r.e2e);
  json_lat(f, "latency_consumer", r.consumer);
  json_lat(f, "latency_in_daemon", r.in_daemon);
  const pitseg_status& s = r.final_status;
  std::fprintf(f,
               "  \"daemon_counters\": {\"frames_received\": %llu, \"frames_published\": %llu, \"frames_skipped\": %llu, "
               "\"frames_dropped\": %llu, \"deadline_misses\": %llu, \"packets_received\": %llu, \"packets_missing\": %llu, "
               "\"packets_rejected\": %llu, \"nav_samples\": %llu, \"nav_rejected\": %llu, \"frames_fallback\": %llu, "
               "\"tiles_loaded\": %u},\n",
               u(s.frames_received), u(s.frames_published), u(s.frames_skipped), u(s.frames_dropped), u(s.deadline_misses),
               u(s.packets_received), u(s.packets_missing), u(s.packets_rejected), u(s.nav_samples), u(s.nav_rejected),
               u(s.frames_fallback), s.tiles_loaded);
  std::fprintf(f, "  \"accounted\": %s, \"frames_not_received\": %lld, \"alive\": %s, \"exit\": ", r.accounted ? "true" : "false",
               static_cast<long long>(r.frames_not_received), r.alive ? "true" : "false");
  json_str(f, r.exit_text);
  std::fputs(",\n  \"status_flags_seen\": ", f);
  json_str(f, flag_words(r.status_flags_seen));
  std::fputs(", \"frame_flags_seen\": ", f);
  json_str(f, flag_words(r.frame_flags_seen));
  std::fputs(",\n  \"cpu_percent\": ", f);
  json_num(f, r.cpu_percent);
  std::fprintf(f, ", \"rss_start_kb\": %llu, \"rss_end_kb\": %llu, \"rss_max_kb\": %llu, \"max_heartbeat_gap_s\": %.3f,\n",
               u(r.proc_start.rss_kb), u(r.proc_end.rss_kb), u(r.rss_max_kb), r.max_status_gap_s);
  std::fprintf(f, "  \"reader\": {\"stale_reads\": %llu, \"missed\": %llu, \"writer_restarts\": %llu},\n", u(r.stale_reads),
               u(r.reader_missed), u(r.writer_restarts));
  std::fprintf(f, "  \"truth\": {\"frames\": %llu, \"scored\": %llu, \"roi_r_tp\": ", u(r.truth_frames), u(r.scored_frames));
  json_num(f, r.roi.r_tp());
  std::fputs(", \"roi_r_fp\": ", f);
  json_num(f, r.roi.r_fp());
  std::fputs(", \"all_r_tp\": ", f);
  json_num(f, r.all.r_tp());
  std::fputs(", \"all_r_fp\": ", f);
  json_num(f, r.all.r_fp());
  std::fputs("},\n  \"faults\": [", f);
  for (std::size_t i = 0; i < r.faults.size(); ++i) {
    const FaultResult& x = r.faults[i];
    std::fputs(i == 0 ? "\n    {\"fault\": " : ",\n    {\"fault\": ", f);
    json_str(f, describe(x.spec));
    std::fputs(", \"expected\": ", f);
    json_str(f, x.expected);
    std::fputs(", \"flags\": ", f);
    json_str(f, flag_words(x.status_flags | x.frame_flags));
    std::fprintf(f,
                 ", \"frames_sent\": %llu, \"received\": %llu, \"published\": %llu, \"skipped\": %llu, \"dropped\": %llu, "
                 "\"fallback\": %llu, \"packets_missing\": %llu, \"packets_rejected\": %llu, \"recovery_s\": ",
                 u(x.frames_sent), u(x.received), u(x.published), u(x.skipped), u(x.dropped), u(x.fallback),
                 u(x.packets_missing), u(x.packets_rejected));
    json_num(f, x.recovery_s >= 0.0 ? x.recovery_s : std::nan(""));
    std::fprintf(f, ", \"max_heartbeat_gap_s\": %.3f, \"pass\": %s, \"why\": ", x.max_status_gap_s, x.pass ? "true" : "false");
    json_str(f, x.why);
    std::fputs("}", f);
  }
  std::fputs("\n  ],\n  \"notes\": [", f);
  for (std::size_t i = 0; i < r.notes.size(); ++i) {
    if (i > 0) std::fputs(", ", f);
    json_str(f, r.notes[i]);
  }
  std::fputs("]\n}\n", f);
  std::fclose(f);
}

void print_report(std::FILE* out, const BenchReport& r) {
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(out, "pitseg bench: %s\n", r.recording.c_str());
  std::fprintf(out, "  daemon   %s\n  nav      %s\n  shm      %s\n", r.daemon.c_str(), r.nav.c_str(), r.shm.c_str());
  std::fprintf(out, "  played   %.1f s (%u pass%s of %.1f s), %llu frames, %llu datagrams, %llu nav items (%llu dropped by faults)\n",
               r.feed.played_s, r.feed.loops, r.feed.loops == 1 ? "" : "es", r.feed.span_s, u(r.feed.frames),
               u(r.feed.datagrams), u(r.feed.nav_items), u(r.feed.nav_dropped));
  std::fprintf(out, "\n  %-44s %6s %8s %8s %8s %8s\n", "latency (ms)", "n", "p50", "p90", "p99", "max");
  auto line = [&](const char* name, const LatencyStats& s) {
    std::fprintf(out, "  %-44s %6llu %8.2f %8.2f %8.2f %8.2f\n", name, u(s.n), s.p50, s.p90, s.p99, s.max);
  };
  line("last packet sent -> labels in shm", r.e2e);
  line("last packet sent -> copied by the bench", r.consumer);
  line("daemon: last packet received -> published", r.in_daemon);
  auto split = [&](const char* name, const LatencyBreakdown& b) {
    if (b.n == 0) return;
    std::fprintf(out, "  %-18s %4llu frames: %6.2f ms = queue %.2f + nav wait %.2f + segment %.2f (deskew %.2f, map %.2f, "
                      "roi %.2f, registration %.2f, background %.2f, fallback %.2f; %llu fell back) + hand-off %.2f + "
                      "other %.2f\n",
                 name, u(b.n), b.e2e, b.queue, b.nav_wait, b.segment, b.deskew, b.map, b.roi, b.registration,
                 b.background, b.fallback, u(b.fallback_frames), b.handoff, b.other);
  };
  split("median and faster", r.typical);
  split("slowest 1 %", r.slowest);
  const pitseg_status& s = r.final_status;
  std::fprintf(out, "\n  frames   sent %llu, daemon received %llu = published %llu + skipped %llu + dropped %llu (%s); "
                    "never received %lld\n",
               u(r.feed.frames), u(s.frames_received), u(s.frames_published), u(s.frames_skipped), u(s.frames_dropped),
               r.accounted ? "accounted" : "NOT ACCOUNTED", static_cast<long long>(r.frames_not_received));
  std::fprintf(out, "           seen in shm %llu (matched to sent %llu), reader missed %llu, fallback %llu, deadline misses %llu\n",
               u(r.frames_seen), u(r.frames_matched), u(r.reader_missed), u(s.frames_fallback), u(s.deadline_misses));
  std::fprintf(out, "  packets  received %llu, missing %llu, rejected %llu; nav samples %llu, rejected %llu\n",
               u(s.packets_received), u(s.packets_missing), u(s.packets_rejected), u(s.nav_samples), u(s.nav_rejected));
  std::fprintf(out, "  flags    status %s; frames %s\n", flag_words(r.status_flags_seen).c_str(), flag_words(r.frame_flags_seen).c_str());
  if (r.cpu_percent >= 0.0) {
    std::fprintf(out, "  process  CPU %.1f %% of a core; RSS %.1f MB at start, %.1f MB at end, %.1f MB max\n", r.cpu_percent,
                 static_cast<double>(r.proc_start.rss_kb) / 1024.0, static_cast<double>(r.proc_end.rss_kb) / 1024.0,
                 static_cast<double>(r.rss_max_kb) / 1024.0);
  } else {
    std::fprintf(out, "  process  CPU and memory unknown (no pid)\n");
  }
  std::fprintf(out, "  health   %s; max heartbeat gap %.2f s; stale reads %llu; %s\n", r.alive ? "alive throughout" : "DIED",
               r.max_status_gap_s, u(r.stale_reads), r.exit_text.empty() ? "attached" : ("stopped: " + r.exit_text).c_str());
  if (r.truth_frames > 0) {
    std::fprintf(out, "  truth    %llu frames scored (the truth has %llu, every pass): inside the road R_TP %.4f R_FP %.4f; "
                      "all points R_TP %.4f R_FP %.4f\n",
                 u(r.scored_frames), u(r.truth_frames), r.roi.r_tp(), r.roi.r_fp(), r.all.r_tp(), r.all.r_fp());
  }
  if (!r.faults.empty()) {
    std::fprintf(out, "\n  faults\n");
    for (const FaultResult& f : r.faults) {
      std::fprintf(out, "  %s %s\n      expected: %s\n      measured: %s\n", f.pass ? "PASS" : "FAIL", describe(f.spec).c_str(),
                   f.expected.c_str(), f.measured.c_str());
      if (!f.pass) std::fprintf(out, "      why: %s\n", f.why.c_str());
    }
  }
  for (const std::string& n : r.notes) std::fprintf(out, "  note: %s\n", n.c_str());
}

int run_fault_suite(const BenchOptions& base, const fs::path& md_path, double at_s, double for_s) {
  std::vector<FaultResult> results;
  std::vector<std::string> extra;
  for (const FaultKind k : all_fault_kinds()) {
    BenchOptions o = base;
    FaultSpec f = default_fault(k, at_s, for_s);
    if (k == FaultKind::kTileMissing && o.map.empty()) {
      extra.push_back("tile-missing skipped: no --map");
      continue;
    }
    o.faults = {f};
    if (!base.out.empty()) o.out = base.out / fault_name(k);
    std::fprintf(stderr, "fault suite: %s\n", describe(f).c_str());
    try {
      const BenchReport r = run_bench(o);
      if (!r.faults.empty()) {
        FaultResult fr = r.faults.front();
        if (!r.alive) fr.measured += "; DAEMON DIED";
        results.push_back(fr);
      }
    } catch (const std::exception& e) {
      FaultResult fr;
      fr.spec = f;
      fr.expected = expected_text(k);
      fr.measured = std::string("bench error: ") + e.what();
      fr.why = "bench error";
      results.push_back(fr);
    }
  }
  std::ofstream md(md_path);
  if (!md) throw std::runtime_error(md_path.string() + ": cannot write");
  md << "| fault | expected behaviour | measured | result |\n|---|---|---|---|\n";
  int failed = 0;
  for (const FaultResult& r : results) {
    if (!r.pass) ++failed;
    md << "| " << describe(r.spec) << " | " << r.expected << " | " << r.measured << " | "
       << (r.pass ? "pass" : "**fail**: " + r.why) << " |\n";
  }
  for (const std::string& e : extra) md << "\n" << e << "\n";
  return failed;
}

}  // namespace pitseg::bench
