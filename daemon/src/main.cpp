// pitsegd: the real-time ground segmentation daemon (DESIGN.md). Composition only: configuration,
// logging, signals, systemd notification; the pipeline does the work.
#include <CLI/CLI.hpp>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <time.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "pitseg/config/daemon_config.hpp"
#include "pitseg/config/map_files.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/daemon/clock.hpp"
#include "pitseg/daemon/logging.hpp"
#include "pitseg/daemon/pipeline.hpp"
#include "pitseg/daemon/realtime.hpp"
#include "pitseg/daemon/systemd.hpp"

namespace {

namespace fs = std::filesystem;
using namespace pitseg;

struct Options {
  std::string config;
  std::vector<std::string> sets;
  std::string replay;
  bool check = false;
  bool print = false;
  double duration_s = 0.0;
  bool summary = false;
};

// --replay DIR: a recording folder (docs/formats.md "A recording") as the inputs.
std::vector<std::string> replay_overrides(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::is_directory(d)) throw std::runtime_error(dir + ": not a recording folder");
  if (!fs::exists(d / "lidar.pcap")) throw std::runtime_error(dir + ": no lidar.pcap");
  std::vector<std::string> o = {"mode=replay", "lidar.pcap=" + (d / "lidar.pcap").string()};
  if (fs::exists(d / "nav.gpchc")) {
    o.push_back("nav.source=capture");
    o.push_back("nav.capture=" + (d / "nav.gpchc").string());
  } else if (fs::exists(d / "nav.candump.log")) {
    o.push_back("nav.source=capture");
    o.push_back("nav.capture=" + (d / "nav.candump.log").string());
  } else {
    o.push_back("nav.source=none");
  }
  if (fs::exists(d / "rig.yaml")) o.push_back("rig=" + (d / "rig.yaml").string());
  return o;
}

// Loads the rig and the map's metadata the way the pipeline will, so --check-config catches them.
void check_files(const config::DaemonConfig& c) {
  (void)config::load_rig(c.rig);
  if (!c.map.empty()) (void)config::load_map_info(c.map);
  if (c.mode == config::DaemonMode::kReplay && !fs::exists(c.lidar.pcap)) {
    throw std::runtime_error(c.lidar.pcap + ": lidar.pcap: no such file");
  }
  if (c.nav.source == config::NavSource::kCapture && !fs::exists(c.nav.capture)) {
    throw std::runtime_error(c.nav.capture + ": nav.capture: no such file");
  }
}

int run(const Options& o) {
  std::vector<std::string> overrides;
  if (!o.replay.empty()) overrides = replay_overrides(o.replay);
  overrides.insert(overrides.end(), o.sets.begin(), o.sets.end());
  const config::LoadedConfig loaded = config::load_daemon_config(o.config, overrides);
  const config::DaemonConfig& cfg = loaded.config;
  if (o.print) {
    std::fputs(config::format_daemon_config(cfg).c_str(), stdout);
    return 0;
  }
  if (o.check) {
    check_files(cfg);
    std::printf("pitsegd: configuration ok (%s)\n", o.config.empty() ? "defaults" : o.config.c_str());
    return 0;
  }

  daemon::setup_logging(cfg.log, daemon::stderr_is_journal());
  // Signals are taken synchronously by this thread only: block them before any thread starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  if (cfg.realtime.mlockall) {
    const std::string w = daemon::lock_memory();
    if (!w.empty()) spdlog::warn("realtime: {}", w);
  }
  std::unique_ptr<daemon::Pipeline> pipeline;
  try {
    pipeline = std::make_unique<daemon::Pipeline>(cfg);
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
  spdlog::info("pitsegd 0.1.0 starting: {}", pipeline->describe());
  daemon::SystemdNotifier sd;
  pipeline->start();

  const std::int64_t t0 = daemon::mono_ns();
  const std::int64_t status_every = std::int64_t{cfg.output.status_interval_ms} * daemon::kNsPerMs;
  const std::int64_t log_every = std::int64_t{cfg.log.fault_interval_s} * daemon::kNsPerS;
  const std::int64_t wd_every = sd.watchdog_ns() > 0 ? sd.watchdog_ns() / 4 : 0;
  const std::int64_t healthy_within = std::max<std::int64_t>(3 * std::int64_t{cfg.core.period_ms} * daemon::kNsPerMs,
                                                             300 * daemon::kNsPerMs);
  std::int64_t next_status = t0 + status_every, next_log = t0 + log_every, next_wd = t0;
  std::int64_t stop_at = 0;
  std::uint32_t last_flags = 0;
  bool ready = false, stalled = false;
  daemon::FaultLog faults(log_every);
  const timespec slice = daemon::to_timespec(50 * daemon::kNsPerMs);
  for (;;) {
    siginfo_t info{};
    const int sig = sigtimedwait(&signals, &info, &slice);
    const std::int64_t now = daemon::mono_ns();
    if (sig == SIGTERM || sig == SIGINT) {
      stop_at = now;
      spdlog::info("{}: stopping", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      break;
    }
    if (sig == SIGHUP) {
      daemon::reopen_logs();
      spdlog::info("SIGHUP: log file reopened");
    }
    // Read before the status, so that the last frames' flags are logged before a finished replay ends.
    const bool finished = pipeline->finished();
    if (o.duration_s > 0 && static_cast<double>(now - t0) * 1e-9 >= o.duration_s) {
      stop_at = now;
      spdlog::info("--duration reached: stopping");
      break;
    }
    const pitseg_status st = pipeline->status();
    if (!ready && pipeline->published_any()) {
      ready = true;
      sd.ready(daemon::format_status_line(st));
      spdlog::info("first frame published ({:.2f} s after start)", static_cast<double>(now - t0) * 1e-9);
    }
    // The watchdog is fed only while the core loop ticks: a stalled core lets systemd restart us.
    const bool healthy = now - pipeline->core_heartbeat_mono_ns() < healthy_within;
    if (wd_every > 0 && now >= next_wd && healthy) {
      sd.watchdog();
      next_wd = now + wd_every;
    }
    if (!healthy && !stalled) spdlog::error("core loop stalled: watchdog withheld");
    if (healthy && stalled) spdlog::warn("core loop running again");
    stalled = !healthy;
    const std::uint32_t flags = st.flags & ~(PITSEG_FLAG_STOPPING | PITSEG_FLAG_INPUT_ENDED);
    if (flags != last_flags && st.update_mono_ns != 0) {
      const std::string on = daemon::format_flags(flags & ~last_flags);
      const std::string off = daemon::format_flags(last_flags & ~flags);
      if (!on.empty()) spdlog::warn("degraded: {}", on);
      if (!off.empty()) spdlog::info("recovered: {}", off);
      last_flags = flags;
    }
    if (finished) {
      stop_at = now;
      if (pipeline->failed()) {
        spdlog::critical("an input failed for good; exiting so that the service manager restarts pitsegd");
      } else {
        spdlog::info("replay finished");
      }
      break;
    }
    if (now >= next_status) {
      sd.status(daemon::format_status_line(st));
      next_status += status_every;
    }
    if (now >= next_log) {
      spdlog::info("{}", daemon::format_status_line(st));
      next_log += log_every;
    }
    (void)faults.check(pipeline->counters(), now);
  }
  sd.stopping();
  pipeline->request_stop();
  pipeline->join();
  const double stop_ms = static_cast<double>(daemon::mono_ns() - stop_at) * 1e-6;
  const daemon::CounterValues c = pipeline->counters();
  using daemon::Ctr;
  using daemon::value;
  const daemon::RunSummary& sum = pipeline->summary();
  spdlog::info("stopped in {:.1f} ms: frames received {}, published {}, skipped {}, dropped {}; deadline misses {}; "
               "latency p50 {:.2f} p99 {:.2f} max {:.2f} ms",
               stop_ms, value(c, Ctr::kFramesReceived), value(c, Ctr::kFramesPublished), value(c, Ctr::kFramesSkipped),
               value(c, Ctr::kFramesDropped), value(c, Ctr::kDeadlineMisses), sum.latency.percentile_ms(0.5),
               sum.latency.percentile_ms(0.99), sum.latency.max_ms());
  if (o.summary) {
    std::printf("frames received %llu published %llu skipped %llu dropped %llu incomplete %llu\n",
                static_cast<unsigned long long>(value(c, Ctr::kFramesReceived)),
                static_cast<unsigned long long>(value(c, Ctr::kFramesPublished)),
                static_cast<unsigned long long>(value(c, Ctr::kFramesSkipped)),
                static_cast<unsigned long long>(value(c, Ctr::kFramesDropped)),
                static_cast<unsigned long long>(value(c, Ctr::kFramesIncomplete)));
    std::printf("deadline misses %llu, nav late %llu, core ticks %llu, stop %.1f ms\n",
                static_cast<unsigned long long>(value(c, Ctr::kDeadlineMisses)),
                static_cast<unsigned long long>(value(c, Ctr::kNavLate)),
                static_cast<unsigned long long>(value(c, Ctr::kCoreTicks)), stop_ms);
    auto line = [](const char* name, const daemon::LatencyHistogram& h) {
      std::printf("%-34s n %llu  p50 %.2f  p90 %.2f  p99 %.2f  max %.2f ms\n", name,
                  static_cast<unsigned long long>(h.count()), h.percentile_ms(0.5), h.percentile_ms(0.9),
                  h.percentile_ms(0.99), h.max_ms());
    };
    line("latency last packet -> published", sum.latency);
    line("core segment()", sum.core_time);
    line("nav wait", sum.nav_wait);
    std::printf("latency histogram (last packet -> published):\n%s", sum.latency.format_bins(20).c_str());
  }
  return pipeline->failed() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pitsegd - real-time lidar ground segmentation daemon (RS-LiDAR-M1 + CGI-610).\n"
               "Reads the sensors (or a recording), labels every point, publishes to shared memory and UDP."};
  Options o;
  app.add_option("--config,-c", o.config, "YAML configuration (config/pitsegd.yaml documents every field; default: the built-in defaults)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", o.sets, "override one field: --set core.nav_wait_ms=30 (repeatable)");
  app.add_option("--replay", o.replay, "replay a recording folder (lidar.pcap, nav.gpchc or nav.candump.log, rig.yaml)");
  app.add_flag("--check-config", o.check, "check the configuration (and that the rig and map load), then exit");
  app.add_flag("--print-config", o.print, "print the effective configuration as YAML, then exit");
  app.add_option("--duration", o.duration_s, "stop after this many seconds (tests, benchmarks)");
  app.add_flag("--summary", o.summary, "print counters and the latency histogram at exit");
  app.set_version_flag("--version", "pitsegd 0.1.0");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pitsegd: error: %s\n", e.what());
    return 1;
  }
}
