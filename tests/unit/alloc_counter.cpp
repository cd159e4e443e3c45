#include "alloc_counter.hpp"

#include <algorithm>
#include <cstdlib>
#include <new>

namespace pitseg::test {

std::atomic<bool>& counting_allocations() {
  static std::atomic<bool> on{false};
  return on;
}
std::atomic<std::uint64_t>& allocation_count() {
  static std::atomic<std::uint64_t> n{0};
  return n;
}

}  // namespace pitseg::test

void* operator new(std::size_t size) {
  if (pitseg::test::counting_allocations().load(std::memory_order_relaxed)) {
    pitseg::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
// The nothrow and aligned forms too: left to the runtime, their blocks would come back through
// the replaced delete (ASan reports that as an alloc-dealloc mismatch) and go uncounted.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  if (pitseg::test::counting_allocations().load(std::memory_order_relaxed)) {
    pitseg::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  }
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void* operator new(std::size_t size, std::align_val_t align) {
  if (pitseg::test::counting_allocations().load(std::memory_order_relaxed)) {
    pitseg::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  }
  const auto a = static_cast<std::size_t>(align);
  const std::size_t rounded = (std::max<std::size_t>(size, 1) + a - 1) / a * a;
  if (void* p = std::aligned_alloc(a, rounded)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
