// Shared memory: round trip, OK / NO_NEW_FRAME / STALE / WRITER_RESTARTED / NOT_AVAILABLE, a
// killed writer, no torn frame under concurrent writes, a stopped reader process that cannot slow
// the writer, and the standard-library Python reader.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pitseg/drivers/publish/shm_reader.hpp"
#include "pitseg/drivers/publish/shm_writer.hpp"
#include "pitseg/drivers/publish/wire.h"

namespace pitseg::drivers::publish {
namespace {

using namespace std::chrono_literals;

std::int64_t mono() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

std::string unique_name(const char* what) {
  static int n = 0;
  return "/pitseg_t_" + std::to_string(getpid()) + "_" + what + "_" + std::to_string(n++);
}

struct Unlink {
  std::string name;
  ~Unlink() { shm_unlink(name.c_str()); }
};

// A frame whose every byte says which frame it is: a torn copy cannot pass check_frame().
struct Pattern {
  std::vector<std::uint8_t> labels, intensity;
  std::vector<float> x, y, z;
  std::vector<std::int32_t> t;
  explicit Pattern(std::size_t n) : labels(n), intensity(n), x(n), y(n), z(n), t(n) {}
  ShmFrame frame(std::uint64_t k) {
    for (std::size_t i = 0; i < labels.size(); ++i) {
      labels[i] = static_cast<std::uint8_t>(k);
      intensity[i] = static_cast<std::uint8_t>(k * 7);
      x[i] = static_cast<float>(k);
      y[i] = static_cast<float>(i);
      z[i] = -static_cast<float>(k);
      t[i] = static_cast<std::int32_t>(k);
    }
    ShmFrame f;
    f.meta.point_count = static_cast<std::uint32_t>(labels.size());
    f.meta.frame_sequence = k;
    f.meta.stamp_utc_us = static_cast<std::int64_t>(k) * 100'000;
    f.meta.valid_points = static_cast<std::uint32_t>(k);
    f.labels = labels;
    f.x = x;
    f.y = y;
    f.z = z;
    f.intensity = intensity;
    f.time_us = t;
    return f;
  }
};

// Every byte of a copy belongs to the frame its metadata names.
bool check_frame(const ShmFrameCopy& c) {
  const std::uint64_t k = c.meta.frame_sequence;
  if (c.meta.valid_points != static_cast<std::uint32_t>(k)) return false;
  if (c.meta.stamp_utc_us != static_cast<std::int64_t>(k) * 100'000) return false;
  for (std::uint32_t i = 0; i < c.size(); ++i) {
    if (c.labels[i] != static_cast<std::uint8_t>(k)) return false;
    if (c.with_points && (c.x[i] != static_cast<float>(k) || c.z[i] != -static_cast<float>(k) ||
                          c.y[i] != static_cast<float>(i) || c.time_us[i] != static_cast<std::int32_t>(k) ||
                          c.intensity[i] != static_cast<std::uint8_t>(k * 7))) {
      return false;
    }
  }
  return true;
}

TEST(Shm, RoundTripAndStatuses) {
  const std::string name = unique_name("rt");
  Unlink u{name};
  ShmReader r(name, 200ms);
  ShmFrameCopy c;
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kNotAvailable);
  ShmWriter w({name, 4, 2000, 0600});
  Pattern p(1500);
  // Attached now (look-ups are rate-limited to one per 100 ms).
  std::this_thread::sleep_for(120ms);
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kNoNewFrame);
  w.publish(p.frame(5), 111, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  EXPECT_EQ(c.meta.frame_sequence, 5U);
  EXPECT_EQ(c.meta.point_count, 1500U);
  EXPECT_EQ(c.meta.publish_index, 0U);
  EXPECT_EQ(c.meta.publish_real_ns, 111);
  EXPECT_TRUE(check_frame(c));
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kNoNewFrame);
  // Three more: the reader gets the newest and counts the two it never saw.
  for (std::uint64_t k = 6; k <= 8; ++k) w.publish(p.frame(k), 0, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  EXPECT_EQ(c.meta.frame_sequence, 8U);
  EXPECT_EQ(r.missed(), 2U);
  // Status block.
  pitseg_status s{};
  s.frames_published = 4;
  s.flags = PITSEG_FLAG_NO_RTK;
  w.write_status(s);
  pitseg_status got{};
  ASSERT_EQ(r.read_status(got), ShmReadStatus::kOk);
  EXPECT_EQ(got.frames_published, 4U);
  EXPECT_EQ(got.flags, PITSEG_FLAG_NO_RTK);
  // No heartbeat for longer than 200 ms: STALE; a heartbeat: alive again.
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kStale);
  EXPECT_EQ(r.read_status(got), ShmReadStatus::kStale);
  w.heartbeat(mono());
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kNoNewFrame);
  // A frame larger than the slot is cut and counted.
  Pattern big(2500);
  w.publish(big.frame(9), 0, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  EXPECT_EQ(c.size(), 2000U);
  EXPECT_EQ(w.truncated(), 1U);
}

TEST(Shm, CleanStopHandsOutTheLastFrameThenStale) {
  const std::string name = unique_name("stop");
  Unlink u{name};
  ShmReader r(name, 10s);
  ShmFrameCopy c;
  {
    ShmWriter w({name, 2, 100, 0600});
    ASSERT_EQ(r.read_latest(c), ShmReadStatus::kNoNewFrame);
    Pattern p(100);
    w.publish(p.frame(1), 0, mono());
  }  // stopped before the reader looked
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  EXPECT_EQ(c.meta.frame_sequence, 1U);
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kStale);
}

TEST(Shm, NewWriterIsReportedRestarted) {
  const std::string name = unique_name("restart");
  Unlink u{name};
  ShmReader r(name, 10s);
  ShmFrameCopy c;
  Pattern p(64);
  auto a = std::make_unique<ShmWriter>(ShmWriterConfig{name, 2, 64, 0600});
  a->publish(p.frame(1), 0, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  const std::uint64_t first_epoch = r.epoch();
  EXPECT_EQ(first_epoch, a->epoch());
  // A second writer replaces the segment while the first still runs (a restart after a crash
  // looks the same): the old one is marked abandoned, readers move over.
  ShmWriter b({name, 3, 128, 0600});
  EXPECT_NE(b.epoch(), first_epoch);
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kWriterRestarted);
  EXPECT_EQ(r.epoch(), b.epoch());
  EXPECT_EQ(r.max_points(), 128U);
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kNoNewFrame);
  Pattern q(100);
  b.publish(q.frame(7), 0, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  EXPECT_EQ(c.meta.frame_sequence, 7U);
  EXPECT_TRUE(check_frame(c));
  a.reset();  // the old writer going away must not disturb the new segment
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kNoNewFrame);
}

// A new writer marks the old segment abandoned, then unlinks the name and creates its own. A
// reader that looks in between finds the name still holding the old segment: stale, not a
// restart (its epoch would not change); the new segment, once there, is the restart.
TEST(Shm, AbandonedSegmentStillUnderItsNameIsNoRestartYet) {
  const std::string name = unique_name("abandon");
  Unlink u{name};
  ShmReader r(name, 10s);
  ShmFrameCopy c;
  Pattern p(64);
  auto a = std::make_unique<ShmWriter>(ShmWriterConfig{name, 2, 64, 0600});
  a->publish(p.frame(1), 0, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  const std::uint64_t first_epoch = r.epoch();
  {  // the new writer's first step, and no more
    const int fd = shm_open(name.c_str(), O_RDWR, 0);
    ASSERT_GE(fd, 0);
    void* m = mmap(nullptr, sizeof(pitseg_shm_header), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ASSERT_NE(m, MAP_FAILED);
    static_cast<pitseg_shm_header*>(m)->writer_state = PITSEG_WRITER_ABANDONED;
    munmap(m, sizeof(pitseg_shm_header));
    close(fd);
  }
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kStale);
  EXPECT_EQ(r.epoch(), first_epoch);
  ShmWriter b({name, 2, 64, 0600});  // unlinks the name, creates the new segment
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kWriterRestarted);
  EXPECT_EQ(r.epoch(), b.epoch());
  EXPECT_NE(r.epoch(), first_epoch);
}

TEST(Shm, KilledWriterIsStaleThenRestarted) {
  const std::string name = unique_name("kill");
  Unlink u{name};
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ShmWriter w({name, 2, 64, 0600});
    Pattern p(64);
    for (std::uint64_t k = 0;; ++k) {
      w.publish(p.frame(k), 0, mono());
      std::this_thread::sleep_for(10ms);
    }
  }
  ShmReader r(name, 150ms);
  ShmFrameCopy c;
  ShmReadStatus s = ShmReadStatus::kNotAvailable;
  for (int i = 0; i < 300 && s != ShmReadStatus::kOk; ++i) {
    s = r.read_latest(c);
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(s, ShmReadStatus::kOk);
  const std::uint64_t epoch = r.epoch();
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  std::this_thread::sleep_for(300ms);
  s = r.read_latest(c);
  if (s == ShmReadStatus::kOk) s = r.read_latest(c);  // a frame written just before the kill
  EXPECT_EQ(s, ShmReadStatus::kStale);
  ShmWriter again({name, 2, 64, 0600});
  again.heartbeat(mono());
  std::this_thread::sleep_for(120ms);  // the reader looks the name up again at most every 100 ms
  again.heartbeat(mono());
  EXPECT_EQ(r.read_latest(c), ShmReadStatus::kWriterRestarted);
  EXPECT_NE(r.epoch(), epoch);
  Pattern p(64);
  again.publish(p.frame(3), 0, mono());
  ASSERT_EQ(r.read_latest(c), ShmReadStatus::kOk);
  EXPECT_EQ(c.meta.frame_sequence, 3U);
}

// The writer laps two slots as fast as it can while a reader copies full-size frames: every copy
// the reader accepts is whole.
TEST(Shm, NoTornFrameUnderConcurrentWrites) {
  const std::string name = unique_name("torn");
  Unlink u{name};
  constexpr std::size_t kPoints = 157'500;
  ShmWriter w({name, 2, kPoints, 0600});
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> written{0};
  std::thread writer([&] {
    Pattern p(kPoints);
    for (std::uint64_t k = 1; !stop.load(); ++k) {
      w.publish(p.frame(k), 0, mono());
      written.store(k);
    }
  });
  ShmReader r(name, 10s);
  ShmFrameCopy c;
  std::uint64_t ok = 0, bad = 0, torn = 0;
  const auto until = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < until && ok < 400) {
    const ShmReadStatus s = r.read_latest(c);
    if (s == ShmReadStatus::kOk) {
      ++ok;
      if (!check_frame(c)) ++bad;
    } else if (s == ShmReadStatus::kTorn) {
      ++torn;
    }
  }
  stop.store(true);
  writer.join();
  std::printf("[ torn test ] writer %llu frames, reader %llu whole copies, %llu retries, %llu given up\n",
              static_cast<unsigned long long>(written.load()), static_cast<unsigned long long>(ok),
              static_cast<unsigned long long>(r.retries()), static_cast<unsigned long long>(torn));
  EXPECT_GT(ok, 10U);
  EXPECT_EQ(bad, 0U);
  EXPECT_GT(written.load(), ok);
}

// A reader process frozen (SIGSTOP) in the middle of its copy loop holds nothing the writer waits
// for: the writer keeps publishing, and the reader, thawed, still only accepts whole frames.
TEST(Shm, StoppedReaderDoesNotSlowTheWriter) {
  const std::string name = unique_name("slow");
  Unlink u{name};
  constexpr std::size_t kPoints = 157'500;
  ShmWriter w({name, 4, kPoints, 0600});
  Pattern p(kPoints);
  w.publish(p.frame(1), 0, mono());
  auto publish_n = [&](std::uint64_t first, int n) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) w.publish(p.frame(first + static_cast<std::uint64_t>(i)), 0, mono());
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double alone = publish_n(2, 100);
  int pipe_fd[2];
  ASSERT_EQ(pipe(pipe_fd), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipe_fd[0]);
    ShmReader r(name, 60s);
    ShmFrameCopy c;
    int whole = 0, bad = 0;
    // At least 4 s of reading, and until it has read frames after the thaw (the stop itself can
    // outlast 4 s under a sanitizer on a loaded machine); 60 s at most.
    const auto start = std::chrono::steady_clock::now();
    for (;;) {
      const auto t = std::chrono::steady_clock::now();
      if (t - start > 60s || (t - start > 4s && whole > 2)) break;
      if (r.read_latest(c) == ShmReadStatus::kOk) {
        if (check_frame(c)) {
          ++whole;
        } else {
          ++bad;
        }
        if (whole == 1) (void)!write(pipe_fd[1], "r", 1);
      }
    }
    std::_Exit(bad == 0 && whole > 1 ? 0 : 1);
  }
  close(pipe_fd[1]);
  char ch = 0;
  std::uint64_t k = 200;
  while (read(pipe_fd[0], &ch, 1) != 1) w.publish(p.frame(k++), 0, mono());  // until it read one
  kill(child, SIGSTOP);
  const double while_stopped = publish_n(1000, 100);
  kill(child, SIGCONT);
  for (int i = 0; i < 100; ++i) {
    w.publish(p.frame(2000 + static_cast<std::uint64_t>(i)), 0, mono());
    std::this_thread::sleep_for(5ms);
  }
  int status = 0;
  waitpid(child, &status, 0);
  close(pipe_fd[0]);
  std::printf("[ slow reader ] 100 publishes: %.1f ms alone, %.1f ms with the reader frozen\n", alone * 1e3,
              while_stopped * 1e3);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the thawed reader saw a torn frame";
  EXPECT_LT(while_stopped, 10.0);  // sanity bound only: the writer never waits on a reader
}

#ifdef PITSEG_SOURCE_DIR
// The Python reader (standard library only) reads the same frame.
TEST(Shm, PythonReaderReadsTheFrame) {
  if (std::system("python3 --version >/dev/null 2>&1") != 0) GTEST_SKIP() << "no python3";
  const std::string name = unique_name("py");
  Unlink u{name};
  ShmWriter w({name, 2, 1000, 0600});
  Pattern p(900);
  ShmFrame f = p.frame(42);
  for (std::size_t i = 0; i < 900; ++i) p.labels[i] = static_cast<std::uint8_t>(i % 3 == 0 ? 0x81 : 2);
  f.meta.flags = PITSEG_FLAG_NO_RTK;
  w.publish(f, 0, mono());
  std::atomic<bool> stop{false};
  std::thread beat([&] {
    while (!stop.load()) {
      w.heartbeat(mono());
      std::this_thread::sleep_for(20ms);
    }
  });
  const std::string cmd = std::string("python3 ") + PITSEG_SOURCE_DIR + "/daemon/python/pitseg_shm.py --name " + name +
                          " --duration 0.5 --json";
  FILE* out = popen(cmd.c_str(), "r");
  ASSERT_NE(out, nullptr);
  std::string text;
  char buf[4096];
  while (std::fgets(buf, sizeof(buf), out) != nullptr) text += buf;
  const int rc = pclose(out);
  stop.store(true);
  beat.join();
  EXPECT_EQ(rc, 0);
  EXPECT_NE(text.find("\"frame_sequence\": 42"), std::string::npos) << text;
  EXPECT_NE(text.find("\"class_counts\": [0, 300, 600, 0]"), std::string::npos) << text;
  EXPECT_NE(text.find("\"flag_names\": [\"NO_RTK\"]"), std::string::npos) << text;
  EXPECT_NE(text.find("\"frames\": 1"), std::string::npos) << text;
}
#endif

}  // namespace
}  // namespace pitseg::drivers::publish
