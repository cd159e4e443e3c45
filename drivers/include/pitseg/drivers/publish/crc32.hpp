#pragma once
/// @file
/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320, as zlib's crc32()) of the label bytes
/// in a UDP FRAME_END datagram. Dependency-free.

#include <array>
#include <cstdint>
#include <span>

namespace pitseg::drivers::publish {

namespace detail {
constexpr std::array<std::uint32_t, 256> make_crc32_table() noexcept {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();
}  // namespace detail

/// Continues a CRC: crc32_update(0, a + b) == crc32_update(crc32_update(0, a), b).
/// Allocates: no. Thread-safe.
[[nodiscard]] constexpr std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::uint8_t> bytes) noexcept {
  std::uint32_t c = ~crc;
  for (const std::uint8_t b : bytes) c = detail::kCrc32Table[(c ^ b) & 0xFFU] ^ (c >> 8);
  return ~c;
}

}  // namespace pitseg::drivers::publish
