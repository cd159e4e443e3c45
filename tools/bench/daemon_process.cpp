#include "bench/daemon_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bench/feeder.hpp"

namespace pitseg::bench {

bool parse_proc_stat_ticks(const std::string& line, std::uint64_t& ticks) {
  const std::size_t close = line.rfind(')');
  if (close == std::string::npos) return false;
  std::istringstream in(line.substr(close + 1));
  std::string field;
  // After "pid (comm)": field 3 is state; utime is field 14, stime 15.
  std::uint64_t utime = 0, stime = 0;
  for (int i = 3; i <= 15; ++i) {
    if (!(in >> field)) return false;
    if (i == 14 || i == 15) {
      char* end = nullptr;
      const unsigned long long v = std::strtoull(field.c_str(), &end, 10);
      if (end == field.c_str() || *end != '\0') return false;
      (i == 14 ? utime : stime) = v;
    }
  }
  ticks = utime + stime;
  return true;
}

bool parse_vm_rss_kb(const std::string& text, std::uint64_t& kb) {
  const std::size_t at = text.find("VmRSS:");
  if (at == std::string::npos) return false;
  char* end = nullptr;
  const char* p = text.c_str() + at + 6;
  const unsigned long long v = std::strtoull(p, &end, 10);
  if (end == p) return false;
  kb = v;
  return true;
}

bool read_proc(pid_t pid, ProcSample& out) {
  const std::string base = "/proc/" + std::to_string(pid);
  std::ifstream stat(base + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  std::uint64_t ticks = 0;
  if (!parse_proc_stat_ticks(line, ticks)) return false;
  std::ifstream status(base + "/status");
  std::stringstream ss;
  ss << status.rdbuf();
  std::uint64_t kb = 0;
  if (!parse_vm_rss_kb(ss.str(), kb)) return false;  // a zombie has no VmRSS
  out.mono_ns = mono_now_ns();
  out.cpu_s = static_cast<double>(ticks) / static_cast<double>(sysconf(_SC_CLK_TCK));
  out.rss_kb = kb;
  return true;
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !reaped_) (void)stop(2000);
}

void ChildProcess::start(const std::vector<std::string>& argv, const std::string& log_path) {
  if (argv.empty()) throw std::runtime_error("no program to start");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log < 0) throw std::runtime_error(log_path + ": cannot create the daemon log");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(log);
    throw std::runtime_error("fork failed");
  }
  if (pid == 0) {
    ::dup2(log, 1);
    ::dup2(log, 2);
    ::execvp(args[0], args.data());
    std::_Exit(127);
  }
  ::close(log);
  pid_ = pid;
  reaped_ = false;
}

bool ChildProcess::alive() {
  if (pid_ <= 0 || reaped_) return false;
  int st = 0;
  const pid_t r = ::waitpid(pid_, &st, WNOHANG);
  if (r == pid_) {
    reaped_ = true;
    status_ = st;
    return false;
  }
  return true;
}

std::string ChildProcess::stop(int timeout_ms) {
  if (pid_ <= 0) return "not started";
  if (alive()) {
    ::kill(pid_, SIGTERM);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (alive() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (alive()) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      if (::waitpid(pid_, &st, 0) == pid_) {
        reaped_ = true;
        status_ = st;
      }
    }
  }
  return exit_text();
}

std::string ChildProcess::exit_text() const {
  if (!reaped_) return "running";
  if (WIFEXITED(status_)) return "exit " + std::to_string(WEXITSTATUS(status_));
  if (WIFSIGNALED(status_)) return "signal " + std::to_string(WTERMSIG(status_));
  return "?";
}

std::string find_pitsegd() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& p : {self.parent_path().parent_path() / "daemon" / "pitsegd", self.parent_path() / "pitsegd"}) {
      if (fs::exists(p)) return p.string();
    }
  }
  return "pitsegd";
}

}  // namespace pitseg::bench
