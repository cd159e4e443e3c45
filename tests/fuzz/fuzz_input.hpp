#pragma once
// Shared by the libFuzzer targets: reading structure out of the fuzzer's bytes, and a check that
// stops the process (libFuzzer and the replay runner both report an abort as a failure).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string_view>

/// A violated invariant is a bug like a crash: print it and abort.
#define PITSEG_FUZZ_CHECK(cond)                                                         \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (false)

namespace pitseg::fuzz {

/// Consumes the fuzzer's bytes front to back; reads past the end give zeros / empty spans.
class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  [[nodiscard]] bool empty() const noexcept { return pos_ >= size_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return size_ - pos_; }

  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() noexcept {
    const auto lo = u8();
    return static_cast<std::uint16_t>(lo | (u8() << 8));
  }
  std::uint32_t u32() noexcept {
    const std::uint32_t lo = u16();
    return lo | (std::uint32_t{u16()} << 16);
  }
  std::uint64_t u64() noexcept {
    const std::uint64_t lo = u32();
    return lo | (std::uint64_t{u32()} << 32);
  }
  /// Any bit pattern, NaN and infinities included.
  float f32() noexcept {
    const std::uint32_t b = u32();
    float f = 0.0F;
    std::memcpy(&f, &b, sizeof f);
    return f;
  }
  double f64() noexcept {
    const std::uint64_t b = u64();
    double d = 0.0;
    std::memcpy(&d, &b, sizeof d);
    return d;
  }
  /// Up to n bytes (fewer at the end).
  std::span<const std::uint8_t> bytes(std::size_t n) noexcept {
    const std::size_t k = n < remaining() ? n : remaining();
    const std::span<const std::uint8_t> s(data_ + pos_, k);
    pos_ += k;
    return s;
  }
  /// A record: u16 length (little-endian), then that many bytes (fewer at the end).
  std::span<const std::uint8_t> record() noexcept { return bytes(u16()); }
  std::span<const std::uint8_t> rest() noexcept { return bytes(remaining()); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

[[nodiscard]] inline std::string_view as_text(std::span<const std::uint8_t> b) noexcept {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

}  // namespace pitseg::fuzz
