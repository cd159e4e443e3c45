#include "pitseg/daemon/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace pitseg::daemon {

std::string lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return "";
  const int e = errno;
  return std::string("mlockall failed (") + std::strerror(e) +
         "): memory may be paged out; grant CAP_IPC_LOCK or raise LimitMEMLOCK";
}

std::string setup_thread(const std::string& name, const config::ThreadRtConfig& rt) {
  std::string warnings;
  const std::string thread_name = ("pitseg-" + name).substr(0, 15);
  (void)pthread_setname_np(pthread_self(), thread_name.c_str());
  if (rt.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(rt.cpu), &set);
    const int e = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (e != 0) {
      warnings += name + " thread: cannot pin to CPU " + std::to_string(rt.cpu) + " (" + std::strerror(e) + ")";
    }
  }
  if (rt.priority > 0) {
    sched_param p{};
    p.sched_priority = rt.priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (e != 0) {
      if (!warnings.empty()) warnings += "; ";
      warnings += name + " thread: cannot use SCHED_FIFO priority " + std::to_string(rt.priority) + " (" +
                  std::strerror(e) + "): running with normal scheduling; grant CAP_SYS_NICE or LimitRTPRIO";
    }
  }
  return warnings;
}

}  // namespace pitseg::daemon
