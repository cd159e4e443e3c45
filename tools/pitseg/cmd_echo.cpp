// pitseg echo: subscribe to a running pitsegd (shared memory or UDP) and print, once a second,
// the frame rate, the latency from the frame's last packet to its labels here, label statistics
// and the daemon's status; optionally record what arrives as a label folder.
#include <CLI/CLI.hpp>
#include <signal.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "common/label_io.hpp"
#include "pitseg/commands.hpp"
#include "pitseg/core/labels.hpp"
#include "pitseg/drivers/publish/flag_names.hpp"
#include "pitseg/drivers/publish/shm_reader.hpp"
#include "pitseg/drivers/publish/udp_labels.hpp"

namespace pitseg::tools {
namespace {

namespace pub = drivers::publish;

struct EchoOptions {
  std::string shm = "/pitseg";
  int udp_port = -1;
  std::string group;
  double duration_s = 0.0;
  std::string record;
  int stale_ms = 500;
  bool quiet = false;
};

volatile sig_atomic_t g_stop = 0;
void on_signal(int /*sig*/) { g_stop = 1; }

std::int64_t real_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

std::string flag_words(std::uint32_t f) { return drivers::publish::flag_names(f, "ok"); }

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(k, v.size() - 1)];
}

// What one interval (and the whole run) saw.
struct Tally {
  std::uint64_t frames = 0, points = 0, valid = 0, ground = 0, nonground = 0, unclassified = 0, roi = 0,
                fallback = 0, incomplete = 0, missed = 0;
  std::uint32_t flags = 0;
  std::vector<double> latency_ms;
  void add_labels(std::span<const std::uint8_t> labels) {
    for (const std::uint8_t l : labels) {
      const auto c = core::label_class(l);
      if (c == core::LabelClass::kInvalid) continue;
      ++valid;
      if (c == core::LabelClass::kGround) ++ground;
      if (c == core::LabelClass::kNonGround) ++nonground;
      if (c == core::LabelClass::kUnclassified) ++unclassified;
      if (core::label_in_roi(l)) ++roi;
      if (core::label_fallback(l)) ++fallback;
    }
    points += labels.size();
  }
};

void print_interval(double t, double dt, Tally& i, const pitseg_status* st, bool have_status) {
  auto pct = [&](std::uint64_t n) { return i.valid == 0 ? 0.0 : 100.0 * static_cast<double>(n) / static_cast<double>(i.valid); };
  std::printf("%6.1f s  %5.1f frames/s", t, static_cast<double>(i.frames) / dt);
  if (i.missed > 0) std::printf(" (%llu missed)", static_cast<unsigned long long>(i.missed));
  const double p50 = percentile(i.latency_ms, 0.5), p99 = percentile(i.latency_ms, 0.99);
  std::printf("  latency p50 %5.1f p99 %5.1f ms  ground %4.1f%% non-ground %4.1f%% unclassified %4.1f%% "
              "fallback %4.1f%% roi %4.1f%%  frame flags %s\n",
              p50, p99, pct(i.ground), pct(i.nonground), pct(i.unclassified), pct(i.fallback), pct(i.roi),
              flag_words(i.flags).c_str());
  if (have_status && st != nullptr) {
    std::printf("          daemon: %.1f in/s %.1f out/s, skipped %llu dropped %llu misses %llu, nav %.1f/s, "
                "latency p99 %.1f ms, status %s\n",
                static_cast<double>(st->frame_rate_hz), static_cast<double>(st->publish_rate_hz),
                static_cast<unsigned long long>(st->frames_skipped), static_cast<unsigned long long>(st->frames_dropped),
                static_cast<unsigned long long>(st->deadline_misses), static_cast<double>(st->nav_rate_hz),
                static_cast<double>(st->latency_p99_ms), flag_words(st->flags).c_str());
  }
  std::fflush(stdout);
}

int echo(const EchoOptions& o) {
  std::unique_ptr<LabelFolderWriter> rec;
  if (!o.record.empty()) rec = std::make_unique<LabelFolderWriter>(o.record);
  const bool use_udp = o.udp_port >= 0;
  std::unique_ptr<pub::ShmReader> shm;
  std::unique_ptr<pub::UdpLabelReceiver> udp;
  if (use_udp) {
    pub::UdpReceiverConfig c;
    c.port = static_cast<std::uint16_t>(o.udp_port);
    c.multicast_group = o.group;
    udp = std::make_unique<pub::UdpLabelReceiver>(c);
    std::printf("pitseg echo: UDP port %u%s%s\n", udp->port(), o.group.empty() ? "" : " group ", o.group.c_str());
  } else {
    shm = std::make_unique<pub::ShmReader>(o.shm, std::chrono::milliseconds(o.stale_ms));
    std::printf("pitseg echo: shared memory %s\n", o.shm.c_str());
  }
  std::fflush(stdout);

  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  Tally interval, total;
  pitseg_status status{};
  bool have_status = false;
  std::uint64_t restarts = 0, stale_reads = 0, not_available = 0, torn = 0;
  pub::ShmReadStatus last_state = pub::ShmReadStatus::kOk;
  double next_print = 1.0, last_print = 0.0;
  std::uint64_t reader_missed_seen = 0;
  pub::ShmFrameCopy copy;
  copy.with_points = false;

  auto record = [&](std::uint64_t seq, std::int64_t stamp, std::uint32_t valid, std::uint32_t flags,
                    std::uint8_t fallback_reason, std::uint8_t reg, std::span<const std::uint8_t> labels) {
    if (!rec) return;
    static constexpr const char* kReasons[] = {"none", "no-nav", "nav-gap", "nav-quality", "no-map", "low-coverage",
                                               "registration-failed"};
    static constexpr const char* kReg[] = {"off", "ok", "failed"};
    FrameRecord r;
    r.frame = seq;
    r.stamp_utc_us = stamp;
    r.valid_points = valid;
    r.fallback = (flags & PITSEG_FLAG_FALLBACK) != 0;
    r.registration = r.fallback ? (fallback_reason < 7 ? kReasons[fallback_reason] : "?") : (reg < 3 ? kReg[reg] : "?");
    rec->write_frame(r, labels);
  };
  auto take = [&](std::uint64_t seq, std::int64_t stamp, std::int64_t host_last, std::uint32_t valid,
                  std::uint32_t flags, std::uint8_t fallback_reason, std::uint8_t reg,
                  std::span<const std::uint8_t> labels) {
    const double lat = static_cast<double>(real_ns() - host_last) * 1e-6;
    for (Tally* t : {&interval, &total}) {
      ++t->frames;
      t->flags |= flags;
      t->latency_ms.push_back(lat);
      t->add_labels(labels);
      if ((flags & PITSEG_FLAG_FRAME_INCOMPLETE) != 0) ++t->incomplete;
    }
    record(seq, stamp, valid, flags, fallback_reason, reg, labels);
  };

  // SIGINT / SIGTERM end the subscription with the summary.
  g_stop = 0;
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  for (;;) {
    const double t = elapsed();
    if (g_stop != 0 || (o.duration_s > 0 && t >= o.duration_s)) break;
    if (use_udp) {
      udp->poll(50,
                [&](const pub::ReceivedFrame& f) {
                  if (!f.complete) {
                    ++interval.missed;
                    ++total.missed;
                    return;
                  }
                  take(f.frame_sequence, f.end.stamp_utc_us, f.end.host_last_real_ns, f.end.valid_points, f.end.flags,
                       f.end.fallback_reason, f.end.registration_status, f.labels);
                },
                [&](std::uint64_t, const pitseg_status& s) {
                  status = s;
                  have_status = true;
                });
    } else {
      const pub::ShmReadStatus s = shm->read_latest(copy);
      switch (s) {
        case pub::ShmReadStatus::kOk: {
          take(copy.meta.frame_sequence, copy.meta.stamp_utc_us, copy.meta.host_last_real_ns, copy.meta.valid_points,
               copy.meta.flags, copy.meta.fallback_reason, copy.meta.registration_status,
               std::span<const std::uint8_t>(copy.labels.data(), copy.size()));
          break;
        }
        case pub::ShmReadStatus::kNoNewFrame:
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          break;
        case pub::ShmReadStatus::kWriterRestarted:
          ++restarts;
          std::printf("%6.1f s  writer restarted (epoch %llu)\n", t, static_cast<unsigned long long>(shm->epoch()));
          break;
        case pub::ShmReadStatus::kStale:
          ++stale_reads;
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          break;
        case pub::ShmReadStatus::kNotAvailable:
          ++not_available;
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          break;
        case pub::ShmReadStatus::kTorn:
          ++torn;
          break;
        case pub::ShmReadStatus::kBadArgument:
          throw std::runtime_error("shared memory reader: buffers too small");
      }
      if (s != last_state && (s == pub::ShmReadStatus::kStale || s == pub::ShmReadStatus::kNotAvailable)) {
        std::printf("%6.1f s  %s\n", t, s == pub::ShmReadStatus::kStale ? "writer STALE (no heartbeat, or stopped)"
                                                                        : "no segment yet");
        std::fflush(stdout);
      }
      if (s != pub::ShmReadStatus::kNoNewFrame) last_state = s;
      if (shm->read_status(status) == pub::ShmReadStatus::kOk) have_status = true;
    }
    if (t >= next_print) {
      if (!use_udp) {
        const std::uint64_t m = shm->missed();
        interval.missed += m - reader_missed_seen;
        total.missed += m - reader_missed_seen;
        reader_missed_seen = m;
      }
      if (!o.quiet) print_interval(t, t - last_print, interval, &status, have_status);
      interval = Tally{};
      last_print = t;
      next_print += 1.0;
    }
  }
  if (rec) rec->close();
  const double t = std::max(elapsed(), 1e-3);
  auto pct = [&](std::uint64_t n) { return total.valid == 0 ? 0.0 : 100.0 * static_cast<double>(n) / static_cast<double>(total.valid); };
  std::printf("total: %llu frames in %.1f s (%.1f/s), missed %llu, incomplete %llu; latency p50 %.2f p99 %.2f max %.2f ms\n",
              static_cast<unsigned long long>(total.frames), t, static_cast<double>(total.frames) / t,
              static_cast<unsigned long long>(total.missed), static_cast<unsigned long long>(total.incomplete),
              percentile(total.latency_ms, 0.5), percentile(total.latency_ms, 0.99), percentile(total.latency_ms, 1.0));
  std::printf("labels: ground %.1f%%, non-ground %.1f%%, unclassified %.1f%% of valid; fallback %.1f%%, in ROI %.1f%%; "
              "frame flags seen: %s\n",
              pct(total.ground), pct(total.nonground), pct(total.unclassified), pct(total.fallback), pct(total.roi),
              flag_words(total.flags).c_str());
  if (!use_udp) {
    std::printf("reader: writer restarts %llu, stale reads %llu, torn copies retried %llu (given up %llu)\n",
                static_cast<unsigned long long>(restarts), static_cast<unsigned long long>(stale_reads),
                static_cast<unsigned long long>(shm->retries()), static_cast<unsigned long long>(torn));
  } else {
    const auto& s = udp->stats();
    std::printf("udp: datagrams %llu (bad %llu), frames complete %llu, incomplete %llu, abandoned %llu\n",
                static_cast<unsigned long long>(s.datagrams), static_cast<unsigned long long>(s.bad_datagrams),
                static_cast<unsigned long long>(s.frames_complete), static_cast<unsigned long long>(s.frames_incomplete),
                static_cast<unsigned long long>(s.frames_abandoned));
  }
  if (have_status) {
    std::printf("daemon: received %llu, published %llu, skipped %llu, dropped %llu, deadline misses %llu; status %s\n",
                static_cast<unsigned long long>(status.frames_received),
                static_cast<unsigned long long>(status.frames_published),
                static_cast<unsigned long long>(status.frames_skipped),
                static_cast<unsigned long long>(status.frames_dropped),
                static_cast<unsigned long long>(status.deadline_misses), flag_words(status.flags).c_str());
  }
  return 0;
}

}  // namespace

void add_echo_command(CLI::App& app) {
  auto o = std::make_shared<EchoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "echo", "Subscribe to a running pitsegd (shared memory, or UDP) and print rates, latency and label statistics");
  cmd->add_option("--shm", o->shm, "shared-memory name")->capture_default_str();
  cmd->add_option("--udp", o->udp_port, "listen for label datagrams on this port instead of shared memory");
  cmd->add_option("--group", o->group, "with --udp: join this multicast group");
  cmd->add_option("--duration", o->duration_s, "stop after this many seconds (default: until SIGINT/SIGTERM; the summary is printed either way)");
  cmd->add_option("--record", o->record, "write what arrives as a label folder (NNNNNN.label, frames.csv)");
  cmd->add_option("--stale-ms", o->stale_ms, "heartbeat age that counts as STALE")->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "only the summary at the end");
  cmd->callback([o]() { (void)echo(*o); });
}

}  // namespace pitseg::tools
