// pitsegd as a process, as an operator runs it: a simulated-style recording replayed in real
// time with its map, read over shared memory and UDP while it runs, labels identical to
// `pitseg run`; SIGTERM/SIGINT stop within the budget (measured); SIGHUP reopens the log; a
// killed daemon is reported WRITER_RESTARTED when it comes back; config errors name the field and
// line; journald priority prefixes under systemd.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "common/label_io.hpp"
#include "pitseg/drivers/publish/shm_reader.hpp"
#include "pitseg/drivers/publish/udp_labels.hpp"
#include "bench/feeder.hpp"
#include "support/daemon_recording.hpp"
#include "support/temp_dir.hpp"

extern char** environ;

namespace pitseg {
namespace {

namespace fs = std::filesystem;
namespace pub = drivers::publish;
using namespace std::chrono_literals;
using Labels = std::map<std::uint64_t, std::vector<std::uint8_t>>;

const std::string kDaemon = PITSEG_DAEMON_PATH;
const std::string kTool = PITSEG_TOOL_PATH;
const std::string kSource = PITSEG_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A child process with stdout/stderr in files.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& out, const fs::path& err,
        const std::vector<std::string>& extra_env = {}) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::vector<std::string> env_store;
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::string(*e).rfind("JOURNAL_STREAM=", 0) != 0) env_store.emplace_back(*e);
    }
    env_store.insert(env_store.end(), extra_env.begin(), extra_env.end());
    std::vector<char*> envp;
    for (auto& e : env_store) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), envp.data()) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      (void)wait(30s);
    }
  }
  [[nodiscard]] pid_t pid() const { return pid_; }
  void signal(int sig) const { kill(pid_, sig); }
  // Exit status, or -1 on timeout / signal.
  int wait(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      int st = 0;
      const pid_t r = waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      std::this_thread::sleep_for(1ms);
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
};

struct RunResult {
  int status = -1;
  std::string out, err;
};

RunResult run(const std::vector<std::string>& args, const test::TempDir& dir) {
  Child c(args, dir / "run_out.txt", dir / "run_err.txt");
  RunResult r;
  r.status = c.wait(300s);
  r.out = slurp(dir / "run_out.txt");
  r.err = slurp(dir / "run_err.txt");
  return r;
}

std::string shm_name(const char* what) { return "/pitseg_e2e_" + std::to_string(getpid()) + "_" + what; }

// Waits until path contains text (or timeout).
bool wait_for_text(const fs::path& path, const std::string& text, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (slurp(path).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(DaemonE2E, RealTimeReplayWithMapMatchesPitsegRun) {
  test::TempDir dir("e2e_replay");
  test::RecordingSpec spec;
  spec.frames = 30;
  (void)test::write_recording(dir / "rec", spec);
  const fs::path rec = dir / "rec";
  RunResult r = run({kTool, "map", "build", "--survey", rec.string(), "--out", (dir / "map").string()}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run({kTool, "run", rec.string(), "--map", (dir / "map").string(), "--out", (dir / "run").string(), "--quiet"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_NE(r.out.find("map-labelled 30"), std::string::npos) << r.out;  // the map is used
  const tools::LabelFolder reference(dir / "run");
  ASSERT_EQ(reference.frames().size(), 30U);

  const std::string shm = shm_name("replay");
  pub::UdpReceiverConfig uc;
  uc.bind_address = "127.0.0.1";
  uc.port = 0;
  pub::UdpLabelReceiver rx(uc);
  Labels udp, shm_labels;
  std::uint32_t flags_seen = 0;
  std::atomic<bool> stop{false};
  std::thread shm_thread([&] {
    pub::ShmReader reader(shm, 2s);
    pub::ShmFrameCopy c;
    while (!stop.load()) {
      if (reader.read_latest(c) == pub::ShmReadStatus::kOk) {
        shm_labels[c.meta.frame_sequence].assign(c.labels.begin(), c.labels.begin() + c.size());
        flags_seen |= c.meta.flags;
      } else {
        std::this_thread::sleep_for(1ms);
      }
    }
  });
  std::thread udp_thread([&] {
    while (!stop.load()) {
      rx.poll(20, [&](const pub::ReceivedFrame& f) {
        if (f.complete) udp[f.frame_sequence].assign(f.labels.begin(), f.labels.end());
      });
    }
  });
  Child d({kDaemon, "--replay", rec.string(), "--set", "map=" + (dir / "map").string(), "--set",
           "output.shm.name=" + shm, "--set", "output.udp.port=" + std::to_string(rx.port()), "--summary"},
          dir / "d_out.txt", dir / "d_err.txt");
  const int status = d.wait(120s);
  std::this_thread::sleep_for(200ms);
  stop.store(true);
  shm_thread.join();
  udp_thread.join();
  const std::string out = slurp(dir / "d_out.txt");
  ASSERT_EQ(status, 0) << slurp(dir / "d_err.txt");
  std::printf("%s", out.c_str());
  EXPECT_NE(out.find("frames received 30 "), std::string::npos) << out;
  const bool lossless = out.find("published 30 skipped 0 dropped 0") != std::string::npos;
  // The map's Gaussians learn online, so labels equal `pitseg run`'s only while no frame was
  // skipped; on a loaded machine a skip is counted (and the comparison stops there).
  std::uint64_t compare_until = 30;
  if (!lossless) {
    std::uint64_t k = 0;
    while (udp.count(k) != 0) ++k;
    compare_until = k;
    std::printf("[ note ] frames were skipped on this machine: comparing frames 0..%llu\n",
                static_cast<unsigned long long>(compare_until));
  }
  EXPECT_EQ(flags_seen & PITSEG_FLAG_NO_MAP, 0U);
  std::size_t same_udp = 0, same_shm = 0;
  std::vector<std::uint8_t> ref;
  for (std::uint64_t k = 0; k < compare_until; ++k) {
    reference.read_labels(k, ref);
    ASSERT_EQ(udp.count(k), 1U) << "frame " << k << " missing on UDP";
    EXPECT_EQ(udp[k], ref) << "frame " << k << ": UDP labels differ from pitseg run";
    same_udp += udp[k] == ref ? 1 : 0;
    if (shm_labels.count(k) != 0) {
      EXPECT_EQ(shm_labels[k], ref) << "frame " << k << ": shm labels differ from pitseg run";
      same_shm += shm_labels[k] == ref ? 1 : 0;
    }
  }
  std::printf("[ labels ] identical to pitseg run: UDP %zu of %llu frames, shared memory %zu (of %zu read)\n", same_udp,
              static_cast<unsigned long long>(compare_until), same_shm, shm_labels.size());
  EXPECT_GT(shm_labels.size(), 20U);
}

// SIGTERM while frames flow (replay looping at real time) and SIGINT: exit 0, time measured from
// the signal to the process having exited.
TEST(DaemonE2E, SigtermAndSigintStopCleanly) {
  test::TempDir dir("e2e_stop");
  test::RecordingSpec spec;
  spec.frames = 10;
  spec.nav_lead_s = 0.0;
  spec.nav_tail_s = 0.0;
  (void)test::write_recording(dir / "rec", spec);
  std::vector<double> times;
  for (const int sig : {SIGTERM, SIGTERM, SIGTERM, SIGINT}) {
    Child d({kDaemon, "--replay", (dir / "rec").string(), "--set", "replay.loop=true", "--set",
             "replay.exit_at_end=false", "--set", "output.shm.name=" + shm_name("stop"), "--set",
             "output.udp.port=" + std::to_string(bench::free_udp_port())},
            dir / "out.txt", dir / "err.txt");
    ASSERT_TRUE(wait_for_text(dir / "err.txt", "first frame published", 10s)) << slurp(dir / "err.txt");
    std::this_thread::sleep_for(300ms);
    const auto t0 = std::chrono::steady_clock::now();
    d.signal(sig);
    const int status = d.wait(5s);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    times.push_back(ms);
    EXPECT_EQ(status, 0) << slurp(dir / "err.txt");
    const std::string err = slurp(dir / "err.txt");
    EXPECT_NE(err.find(sig == SIGTERM ? "SIGTERM: stopping" : "SIGINT: stopping"), std::string::npos) << err;
    EXPECT_NE(err.find("stopped in "), std::string::npos) << err;
    EXPECT_LT(ms, 2000.0);  // sanity bound; the budget (200 ms) is reported, not asserted
  }
  std::printf("[ stop ] signal -> process exited: %.1f, %.1f, %.1f ms (SIGTERM), %.1f ms (SIGINT)\n", times[0],
              times[1], times[2], times[3]);
}

TEST(DaemonE2E, SighupReopensTheLogFile) {
  test::TempDir dir("e2e_hup");
  test::RecordingSpec spec;
  spec.frames = 5;
  (void)test::write_recording(dir / "rec", spec);
  const fs::path log = dir / "pitsegd.log";
  Child d({kDaemon, "--replay", (dir / "rec").string(), "--set", "log.file=" + log.string(), "--set",
           "replay.speed=0.2", "--set", "output.shm.name=" + shm_name("hup"), "--set", "output.udp.enabled=false"},
          dir / "out.txt", dir / "err.txt");
  ASSERT_TRUE(wait_for_text(log, "starting", 10s)) << slurp(dir / "err.txt");
  fs::rename(log, dir / "pitsegd.log.1");  // what logrotate does
  d.signal(SIGHUP);
  EXPECT_TRUE(wait_for_text(log, "SIGHUP: log file reopened", 5s));
  EXPECT_NE(slurp(dir / "pitsegd.log.1").find("starting"), std::string::npos);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(5s), 0);
  EXPECT_NE(slurp(log).find("stopped in"), std::string::npos);
}

TEST(DaemonE2E, KilledDaemonIsReportedWriterRestarted) {
  test::TempDir dir("e2e_restart");
  test::RecordingSpec spec;
  spec.frames = 10;
  spec.nav_lead_s = 0.0;
  spec.nav_tail_s = 0.0;
  (void)test::write_recording(dir / "rec", spec);
  const std::string shm = shm_name("restart");
  auto start = [&] {
    return std::make_unique<Child>(
        std::vector<std::string>{kDaemon, "--replay", (dir / "rec").string(), "--set", "replay.loop=true", "--set",
                                 "replay.exit_at_end=false", "--set", "output.shm.name=" + shm, "--set",
                                 "output.udp.enabled=false"},
        dir / "out.txt", dir / "err.txt");
  };
  pub::ShmReader reader(shm, 300ms);
  pub::ShmFrameCopy c;
  c.with_points = false;
  auto wait_status = [&](pub::ShmReadStatus want, std::chrono::seconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      const pub::ShmReadStatus s = reader.read_latest(c);
      if (s == want) return true;
      std::this_thread::sleep_for(2ms);
    }
    return false;
  };
  auto d = start();
  ASSERT_TRUE(wait_status(pub::ShmReadStatus::kOk, 15s)) << slurp(dir / "err.txt");
  const std::uint64_t first_epoch = reader.epoch();
  d->signal(SIGKILL);
  d.reset();
  EXPECT_TRUE(wait_status(pub::ShmReadStatus::kStale, 5s));
  d = start();
  EXPECT_TRUE(wait_status(pub::ShmReadStatus::kWriterRestarted, 15s));
  EXPECT_NE(reader.epoch(), first_epoch);
  EXPECT_TRUE(wait_status(pub::ShmReadStatus::kOk, 15s));
  d->signal(SIGTERM);
  EXPECT_EQ(d->wait(5s), 0);
  shm_unlink(shm.c_str());
}

TEST(DaemonE2E, ConfigurationErrorsNameFieldAndLine) {
  test::TempDir dir("e2e_config");
  {
    std::ofstream f(dir / "bad.yaml");
    f << "mode: live\ncore:\n  nav_wait_ms: 5000\n";
  }
  RunResult r = run({kDaemon, "--check-config", "--config", (dir / "bad.yaml").string()}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("bad.yaml:3: core.nav_wait_ms: outside 0..1000 (got 5000)"), std::string::npos) << r.err;
  {
    std::ofstream f(dir / "bad2.yaml");
    f << "output:\n  udp:\n    prot: 7700\n";
  }
  r = run({kDaemon, "--config", (dir / "bad2.yaml").string()}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("bad2.yaml:3: output.udp.prot: unknown field"), std::string::npos) << r.err;
  // A missing rig is named by --check-config, as the daemon would at start.
  r = run({kDaemon, "--check-config", "--config", kSource + "/config/pitsegd.yaml", "--set", "rig=/nonexistent/rig.yaml"}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("/nonexistent/rig.yaml"), std::string::npos) << r.err;
  // The shipped file is valid, and --print-config prints it back.
  r = run({kDaemon, "--check-config", "--config", kSource + "/config/pitsegd.yaml", "--set", "rig=" + kSource + "/config/rig.yaml"}, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  r = run({kDaemon, "--print-config", "--config", kSource + "/config/pitsegd.yaml"}, dir);
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, slurp(kSource + "/config/pitsegd.yaml"));
}

TEST(DaemonE2E, JournaldPriorityPrefixesUnderSystemd) {
  test::TempDir dir("e2e_journal");
  test::RecordingSpec spec;
  spec.frames = 5;
  (void)test::write_recording(dir / "rec", spec);
  const fs::path err = dir / "err.txt";
  { std::ofstream touch(err); }
  struct stat st {};
  ASSERT_EQ(stat(err.c_str(), &st), 0);
  // systemd sets JOURNAL_STREAM to the device and inode of the stream it gave as stderr.
  Child d({kDaemon, "--replay", (dir / "rec").string(), "--set", "replay.speed=4", "--set",
           "output.shm.name=" + shm_name("journal"), "--set", "output.udp.enabled=false"},
          dir / "out.txt", err, {"JOURNAL_STREAM=" + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino)});
  EXPECT_EQ(d.wait(30s), 0);
  const std::string text = slurp(err);
  EXPECT_NE(text.find("<6>pitsegd 0.1.0 starting"), std::string::npos) << text;
  EXPECT_NE(text.find("<4>degraded: "), std::string::npos) << text;  // no map: NO_MAP, FALLBACK
  EXPECT_EQ(text.find("[info]"), std::string::npos) << "journald stamps lines itself: no own prefix";
}

}  // namespace
}  // namespace pitseg
