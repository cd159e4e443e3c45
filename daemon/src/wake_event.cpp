#include "pitseg/daemon/wake_event.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

#include "pitseg/daemon/clock.hpp"

namespace pitseg::daemon {

namespace {

constexpr std::uint32_t kClear = 0, kSet = 1, kSleeping = 2;

std::uint32_t* word(std::atomic<std::uint32_t>& a) noexcept { return reinterpret_cast<std::uint32_t*>(&a); }

}  // namespace

void WakeEvent::set() noexcept {
  if (state_.exchange(kSet, std::memory_order_acq_rel) == kSleeping) {
    syscall(SYS_futex, word(state_), FUTEX_WAKE_PRIVATE, 1, nullptr, nullptr, 0);
  }
}

bool WakeEvent::wait_until(std::int64_t deadline) noexcept {
  for (;;) {
    std::uint32_t s = state_.load(std::memory_order_acquire);
    if (s == kSet) {
      if (state_.compare_exchange_strong(s, kClear, std::memory_order_acq_rel)) return true;
      continue;
    }
    if (s == kClear && !state_.compare_exchange_strong(s, kSleeping, std::memory_order_acq_rel)) continue;
    const timespec ts = to_timespec(deadline);
    // FUTEX_WAIT_BITSET takes an absolute CLOCK_MONOTONIC timeout (no FUTEX_CLOCK_REALTIME).
    const long r = syscall(SYS_futex, word(state_), FUTEX_WAIT_BITSET_PRIVATE, kSleeping, &ts, nullptr,
                           FUTEX_BITSET_MATCH_ANY);
    if (r != 0 && errno == ETIMEDOUT) {
      std::uint32_t sleeping = kSleeping;
      if (state_.compare_exchange_strong(sleeping, kClear, std::memory_order_acq_rel)) return false;
      // set() raced the timeout: take it.
    }
  }
}

}  // namespace pitseg::daemon
