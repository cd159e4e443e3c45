#pragma once
// Seqlock primitives on shared memory. The bytes of a slot are written and read concurrently by
// design (the sequence counter tells a reader afterwards whether its copy is whole), so every
// access to them is atomic: data stores are release stores and data loads acquire loads, which
// is what makes the protocol correct without fences (a reader that sees any byte of a newer
// write is guaranteed to see the odd counter that preceded it) and keeps ThreadSanitizer quiet.
// On x86-64 both compile to plain moves; the writer never waits on a reader.

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace pitseg::drivers::publish::detail {

// dst in shared memory (8-byte aligned), src ordinary memory.
inline void store_words(void* dst, const void* src, std::size_t bytes) noexcept {
  auto* d = static_cast<std::uint8_t*>(dst);
  const auto* s = static_cast<const std::uint8_t*>(src);
  std::size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, s + i, 8);
    __atomic_store_n(reinterpret_cast<std::uint64_t*>(d + i), w, __ATOMIC_RELEASE);
  }
  for (; i < bytes; ++i) __atomic_store_n(d + i, s[i], __ATOMIC_RELEASE);
}

// src in shared memory (8-byte aligned), dst ordinary memory.
inline void load_words(void* dst, const void* src, std::size_t bytes) noexcept {
  auto* d = static_cast<std::uint8_t*>(dst);
  const auto* s = static_cast<const std::uint8_t*>(src);
  std::size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    const std::uint64_t w =
        __atomic_load_n(reinterpret_cast<const std::uint64_t*>(s + i), __ATOMIC_ACQUIRE);
    std::memcpy(d + i, &w, 8);
  }
  for (; i < bytes; ++i) d[i] = __atomic_load_n(s + i, __ATOMIC_ACQUIRE);
}

template <typename T>
inline T load_acquire(const T* p) noexcept {
  return __atomic_load_n(p, __ATOMIC_ACQUIRE);
}
template <typename T>
inline void store_release(T* p, T v) noexcept {
  __atomic_store_n(p, v, __ATOMIC_RELEASE);
}

// Writer: the counter goes odd before the data, even after it.
inline void seq_begin(std::uint32_t* seq) noexcept { __atomic_fetch_add(seq, 1U, __ATOMIC_ACQ_REL); }
inline void seq_end(std::uint32_t* seq) noexcept { __atomic_fetch_add(seq, 1U, __ATOMIC_RELEASE); }

}  // namespace pitseg::drivers::publish::detail
