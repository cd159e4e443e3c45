#pragma once
/// @file
/// The lock-free single-producer/single-consumer ring every pair of daemon threads talks over
/// (boost::lockfree::spsc_queue with its capacity fixed at construction). Rings carry indices
/// into preallocated pools, or small plain values.

#include <boost/lockfree/spsc_queue.hpp>
#include <cstddef>

namespace pitseg::daemon {

/// push() from one thread, pop() from one other thread. Allocates only in the constructor;
/// push and pop never block (full / empty return false).
template <typename T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity) : queue_(capacity) {}

  /// Producer side. false when full (the caller counts the drop).
  bool push(const T& v) noexcept { return queue_.push(v); }
  /// Consumer side. false when empty.
  bool pop(T& out) noexcept { return queue_.pop(out); }
  /// Consumer side: elements ready to pop.
  [[nodiscard]] std::size_t available() const noexcept { return queue_.read_available(); }
  /// Consumer side.
  [[nodiscard]] bool empty() const noexcept { return queue_.read_available() == 0; }

 private:
  boost::lockfree::spsc_queue<T> queue_;
};

}  // namespace pitseg::daemon
