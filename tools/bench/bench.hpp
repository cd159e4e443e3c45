#pragma once
/// @file
/// `pitseg bench`: the hardware-in-the-loop bench (docs/bench.md). Plays a recording to pitsegd
/// as the sensors would (feeder.hpp), reads its shared memory as a consumer would (monitor.hpp),
/// injects faults (faults.hpp), and reports latency, frame accounting, CPU, memory, label
/// quality against the truth, and per fault what the daemon did.

#include <sys/types.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/daemon_process.hpp"
#include "bench/faults.hpp"
#include "bench/feeder.hpp"
#include "bench/monitor.hpp"

namespace pitseg::bench {

struct BenchOptions {
  std::filesystem::path recording;
  std::filesystem::path map;         ///< spawn: the daemon's map ("" = none)
  std::string daemon;                ///< spawn: pitsegd path ("" = find_pitsegd())
  std::vector<std::string> sets;     ///< spawn: extra `--set field=value` for the daemon
  bool attach = false;               ///< drive a running daemon instead of spawning one
  std::string address = "127.0.0.1";
  std::uint16_t msop_port = 0;       ///< 0: spawn picks a free port; attach: 6699
  std::uint16_t difop_port = 0;      ///< 0: spawn picks a free port; attach: 7788
  std::string nav = "auto";          ///< serial | can | none | auto (serial when nav.gpchc exists)
  std::uint16_t cannelloni_port = 0; ///< can: 0 = spawn picks one; attach: 20000
  std::string pty_link;              ///< attach: make this symlink to the pty (the daemon's nav.device)
  std::string shm;                   ///< "" = spawn: /pitseg_bench_<pid>; attach: /pitseg
  pid_t pid = 0;                     ///< attach: the daemon's pid, for CPU and memory (0 = unknown)
  double speed = 1.0;
  double duration_s = 0.0;           ///< > 0: loop the recording for this long
  std::vector<FaultSpec> faults;
  std::uint64_t seed = 1;
  std::filesystem::path out;         ///< report files (histogram PNG, JSON, daemon log); "" = none
  bool progress = true;
  double settle_s = 1.5;             ///< after the last packet, before the final status
  double startup_timeout_s = 60.0;   ///< spawn: wait this long for the daemon's first status
  int status_interval_ms = 200;      ///< spawn: output.status_interval_ms
};

struct LatencyStats {
  std::uint64_t n = 0;
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, max = 0.0, mean = 0.0;  ///< ms
};
[[nodiscard]] LatencyStats latency_stats(std::vector<double> ms);

/// What the daemon did about one fault.
struct FaultResult {
  FaultSpec spec;
  std::string expected;             ///< expected behaviour, in words
  std::uint32_t status_flags = 0;   ///< status flags seen in the window and its grace beyond the baseline
  std::uint32_t frame_flags = 0;    ///< frame flags seen likewise
  std::uint64_t frames_sent = 0;    ///< by the feeder, window + grace
  std::uint64_t received = 0, published = 0, skipped = 0, dropped = 0, fallback = 0;  ///< daemon counters, deltas
  std::uint64_t packets_missing = 0, packets_rejected = 0, nav_rejected = 0;         ///< deltas
  std::uint64_t published_in_window = 0;   ///< daemon counter delta over the window alone
  double recovery_s = -1.0;         ///< fault end -> flags back to the baseline and a clean frame (-1: not within the grace)
  double max_status_gap_s = 0.0;    ///< largest heartbeat gap (status update_mono_ns) in window + grace
  bool stalled = false;
  double r_tp_window = -1.0, r_tp_before = -1.0;  ///< scope A over frames sent in the window / the 3 s before (-1: none)
  double r_fp_window = -1.0, r_fp_before = -1.0;
  bool pass = false;
  std::string measured;             ///< one line
  std::string why;                  ///< failed criteria
};

/// Where the latency of a group of frames went, means in ms, from the daemon's slot metadata;
/// "other" is the rest of last packet sent -> labels in shm (socket, assembly, writing the slot).
struct LatencyBreakdown {
  std::uint64_t n = 0, fallback_frames = 0;
  double e2e = 0.0, queue = 0.0, nav_wait = 0.0, segment = 0.0, deskew = 0.0, map = 0.0, roi = 0.0,
         registration = 0.0, background = 0.0, fallback = 0.0, handoff = 0.0, other = 0.0;
};

struct BenchReport {
  std::string recording;
  std::string daemon;               ///< command line or "attached"
  std::string shm;
  std::string nav;                  ///< serial (pty path) | can (port) | none
  FeedResult feed;
  std::uint64_t frames_seen = 0, frames_matched = 0;
  LatencyStats e2e;                 ///< last packet sent -> labels in shm (publish_real_ns)
  LatencyStats consumer;            ///< last packet sent -> the bench's copy complete
  LatencyStats in_daemon;           ///< daemon: last packet received -> published
  std::vector<double> e2e_ms;
  LatencyBreakdown typical;         ///< the frames at or below the median e2e latency
  LatencyBreakdown slowest;         ///< the slowest 1 % (at or above the p99)
  bool have_status = false;
  pitseg_status final_status{};
  bool accounted = false;           ///< received == published + skipped + dropped
  std::int64_t frames_not_received = 0;  ///< frames sent - frames the daemon received
  std::uint32_t status_flags_seen = 0, frame_flags_seen = 0;
  ProcSample proc_start, proc_end;
  std::uint64_t rss_max_kb = 0;
  double cpu_percent = -1.0;        ///< of one core, over the playback
  double wall_s = 0.0;
  bool alive = true;                ///< never died during the run
  std::string exit_text;            ///< spawn: how it stopped after SIGTERM
  double max_status_gap_s = 0.0;
  std::uint64_t stale_reads = 0, reader_missed = 0, writer_restarts = 0;
  std::uint64_t scored_frames = 0, truth_frames = 0;
  core::Confusion roi, all;         ///< pooled over the scored frames
  std::vector<FaultResult> faults;
  std::vector<std::string> notes;
};

/// Runs one bench. Throws std::runtime_error on setup errors (recording, daemon start).
[[nodiscard]] BenchReport run_bench(const BenchOptions& o);

/// The per-fault analysis (pure: from what the monitor and feeder recorded).
[[nodiscard]] FaultResult analyse_fault(const FaultSpec& f, double grace_end_s, const std::vector<SeenFrame>& frames,
                                        const std::vector<StatusSample>& statuses, const std::vector<SentFrame>& sent,
                                        std::int64_t start_mono_ns);

/// Flag words ("NO_NAV,FALLBACK"; "-" for none).
[[nodiscard]] std::string flag_words(std::uint32_t flags);
void print_report(std::FILE* out, const BenchReport& r);
void write_report_json(const std::filesystem::path& path, const BenchReport& r);
/// One row per frame seen in shared memory: latency and where it went (docs/bench.md).
void write_frames_csv(const std::filesystem::path& path, const std::vector<SeenFrame>& frames);
/// Latency histogram picture (OpenCV): bars per bin with p50/p99 marked.
void write_latency_png(const std::filesystem::path& path, const std::vector<double>& ms, const std::string& title);

/// The fault suite: every fault kind on its own fresh daemon, with the same options otherwise;
/// writes a markdown table to md_path and returns the number of failed faults.
int run_fault_suite(const BenchOptions& base, const std::filesystem::path& md_path, double at_s, double for_s);

}  // namespace pitseg::bench
