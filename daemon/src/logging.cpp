#include "pitseg/daemon/logging.hpp"

#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace pitseg::daemon {

namespace {

class StderrSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit StderrSink(bool journal) : journal_(journal) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t out;
    formatter_->format(msg, out);
    if (journal_) std::fprintf(stderr, "<%d>", journal_priority(static_cast<int>(msg.level)));
    std::fwrite(out.data(), 1, out.size(), stderr);
  }
  void flush_() override { std::fflush(stderr); }

 private:
  bool journal_;
};

class ReopenableFileSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit ReopenableFileSink(std::string path) : path_(std::move(path)) { open(); }
  ~ReopenableFileSink() override {
    if (file_ != nullptr) std::fclose(file_);
  }
  void reopen() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
    open();
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (file_ == nullptr) return;
    spdlog::memory_buf_t out;
    formatter_->format(msg, out);
    std::fwrite(out.data(), 1, out.size(), file_);
  }
  void flush_() override {
    if (file_ != nullptr) std::fflush(file_);
  }

 private:
  void open() {
    file_ = std::fopen(path_.c_str(), "a");
    if (file_ == nullptr) {
      throw std::runtime_error(path_ + ": cannot open log file (" + std::strerror(errno) + ")");
    }
  }
  std::string path_;
  std::FILE* file_ = nullptr;
};

std::mutex g_sinks_mutex;
std::shared_ptr<ReopenableFileSink> g_file_sink;

}  // namespace

bool stderr_is_journal() noexcept {
  const char* js = std::getenv("JOURNAL_STREAM");
  if (js == nullptr) return false;
  unsigned long long dev = 0, ino = 0;
  if (std::sscanf(js, "%llu:%llu", &dev, &ino) != 2) return false;
  struct stat st {};
  if (fstat(2, &st) != 0) return false;
  return st.st_dev == dev && st.st_ino == ino;
}

int journal_priority(int level) noexcept {
  switch (static_cast<spdlog::level::level_enum>(level)) {
    case spdlog::level::trace:
    case spdlog::level::debug: return 7;
    case spdlog::level::info: return 6;
    case spdlog::level::warn: return 4;
    case spdlog::level::err: return 3;
    case spdlog::level::critical: return 2;
    default: return 6;
  }
}

void setup_logging(const config::LogConfig& c, bool journal) {
  auto err = std::make_shared<StderrSink>(journal);
  // journald stamps and tags each line itself.
  err->set_pattern(journal ? "%v" : "[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] %v");
  std::vector<spdlog::sink_ptr> sinks{err};
  std::shared_ptr<ReopenableFileSink> file;
  if (!c.file.empty()) {
    file = std::make_shared<ReopenableFileSink>(c.file);
    file->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
    sinks.push_back(file);
  }
  auto logger = std::make_shared<spdlog::logger>("pitsegd", sinks.begin(), sinks.end());
  logger->set_level(spdlog::level::from_str(c.level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  const std::lock_guard<std::mutex> lock(g_sinks_mutex);
  g_file_sink = file;
}

void reopen_logs() {
  std::shared_ptr<ReopenableFileSink> f;
  {
    const std::lock_guard<std::mutex> lock(g_sinks_mutex);
    f = g_file_sink;
  }
  if (!f) return;
  try {
    f->reopen();
  } catch (const std::exception& e) {
    spdlog::error("log: {}", e.what());
  }
}

int FaultLog::check(const CounterValues& now, std::int64_t mono) {
  int lines = 0;
  for (std::size_t i = 0; i < kCounterCount; ++i) {
    const CounterInfo& info = counter_info(static_cast<Ctr>(i));
    if (!info.fault || now[i] <= logged_[i]) continue;
    const bool first = logged_[i] == 0 && when_[i] == 0;
    if (!first && mono - when_[i] < interval_ns_) continue;
    const std::uint64_t delta = now[i] - logged_[i];
    const double secs = first ? 0.0 : static_cast<double>(mono - when_[i]) * 1e-9;
    if (first) {
      spdlog::warn("fault: {} {} (first seen; further ones summarised every {} s)", delta, info.name,
                   interval_ns_ / 1'000'000'000);
    } else {
      spdlog::warn("fault: {} {} in the last {:.0f} s (total {})", delta, info.name, secs, now[i]);
    }
    logged_[i] = now[i];
    when_[i] = mono;
    ++lines;
  }
  return lines;
}

}  // namespace pitseg::daemon
