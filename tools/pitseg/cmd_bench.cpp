// pitseg bench: the hardware-in-the-loop bench (docs/bench.md). Plays a recording to pitsegd the
// way the sensors would (UDP MSOP/DIFOP at the packet pace, nav over a pty or cannelloni),
// subscribes to its shared memory, injects faults, and reports latency, frame accounting, CPU,
// memory, label quality and what the daemon did about each fault.
#include <CLI/CLI.hpp>
#include <signal.h>

#include <cstdio>
#include <memory>

#include "bench/bench.hpp"
#include "pitseg/commands.hpp"

namespace pitseg::tools {
namespace {

struct BenchCli {
  bench::BenchOptions o;
  std::vector<std::string> faults;
  std::string json;
  bool no_progress = false;
  std::string suite;
  double suite_at = 6.0;
  double suite_for = 4.0;
  int pid = 0;
};

int run(BenchCli& c) {
  for (const std::string& f : c.faults) c.o.faults.push_back(bench::parse_fault(f));
  c.o.progress = !c.no_progress;
  c.o.pid = c.pid;
  signal(SIGPIPE, SIG_IGN);
  if (!c.suite.empty()) {
    if (!c.o.faults.empty()) throw std::runtime_error("--fault-suite runs its own faults; leave out --fault");
    const int failed = bench::run_fault_suite(c.o, c.suite, c.suite_at, c.suite_for);
    std::printf("fault suite: %d failed; table in %s\n", failed, c.suite.c_str());
    return failed == 0 ? 0 : 2;
  }
  const bench::BenchReport r = bench::run_bench(c.o);
  bench::print_report(stdout, r);
  if (!c.json.empty()) bench::write_report_json(c.json, r);
  if (!c.o.out.empty()) std::printf("\nwrote %s/latency.png, report.json, pitsegd.log\n", c.o.out.string().c_str());
  bool ok = r.alive && r.accounted;
  for (const auto& f : r.faults) ok = ok && f.pass;
  return ok ? 0 : 2;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto c = std::make_shared<BenchCli>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Hardware-in-the-loop bench: play a recording to pitsegd as the sensors would, inject faults, measure");
  cmd->add_option("recording", c->o.recording, "recording folder (lidar.pcap, nav.gpchc or nav.candump.log, rig.yaml, truth/)")
      ->required();
  cmd->add_option("--map", c->o.map, "spawned daemon: prior map folder");
  cmd->add_option("--daemon", c->o.daemon, "spawned daemon: pitsegd binary (default: next to pitseg, else PATH)");
  cmd->add_option("--set", c->o.sets, "spawned daemon: extra configuration override field=value (repeatable)");
  cmd->add_flag("--attach", c->o.attach, "drive an already running daemon (its addresses and shm name below) instead of spawning one");
  cmd->add_option("--address", c->o.address, "where the daemon's MSOP/DIFOP sockets listen")->capture_default_str();
  cmd->add_option("--msop-port", c->o.msop_port, "MSOP port (spawn default: a free one; attach: 6699)");
  cmd->add_option("--difop-port", c->o.difop_port, "DIFOP port (spawn default: a free one; attach: 7788)");
  cmd->add_option("--nav", c->o.nav, "navigation: serial (a pty), can (cannelloni), none, auto")->capture_default_str();
  cmd->add_option("--cannelloni-port", c->o.cannelloni_port, "CAN nav: the daemon's cannelloni port (attach: 20000)");
  cmd->add_option("--pty-link", c->o.pty_link, "make this symlink to the bench's pty (point the daemon's nav.device at it)");
  cmd->add_option("--shm", c->o.shm, "shared-memory name (spawn: /pitseg_bench_<pid>; attach: /pitseg)");
  cmd->add_option("--pid", c->pid, "attach: the daemon's pid, for CPU and memory");
  cmd->add_option("--speed", c->o.speed, "playback speed (1 = real time)")->capture_default_str();
  cmd->add_option("--duration", c->o.duration_s, "loop the recording for this many seconds (serial nav)");
  cmd->add_option("--fault", c->faults, "inject NAME[:at=S,for=S,key=value...] (repeatable; docs/bench.md lists them)");
  cmd->add_option("--seed", c->o.seed, "random faults' seed")->capture_default_str();
  cmd->add_option("--out", c->o.out, "write latency.png, report.json and the daemon's log here");
  cmd->add_option("--json", c->json, "also write the report as JSON to this file");
  cmd->add_option("--settle", c->o.settle_s, "seconds to wait after the last packet")->capture_default_str();
  cmd->add_flag("--no-progress", c->no_progress, "no progress bar");
  cmd->add_option("--fault-suite", c->suite, "run every fault on its own fresh daemon and write a markdown table here");
  cmd->add_option("--suite-at", c->suite_at, "fault suite: fault start, s")->capture_default_str();
  cmd->add_option("--suite-for", c->suite_for, "fault suite: fault duration, s")->capture_default_str();
  cmd->callback([c]() {
    const int rc = run(*c);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace pitseg::tools
