#pragma once
// The PITSEG_FLAG_* bits of wire.h as words, for logs and reports: "NO_NAV,FALLBACK".

#include <cstdint>
#include <string>
#include <utility>

#include "pitseg/drivers/publish/wire.h"

namespace pitseg::drivers::publish {

/// Comma-separated names of the set bits, in bit order; `none` when no bit is set.
[[nodiscard]] inline std::string flag_names(std::uint32_t flags, const char* none = "") {
  static constexpr std::pair<std::uint32_t, const char*> kNames[] = {
      {PITSEG_FLAG_NO_NAV, "NO_NAV"},
      {PITSEG_FLAG_NO_RTK, "NO_RTK"},
      {PITSEG_FLAG_NO_MAP, "NO_MAP"},
      {PITSEG_FLAG_REGISTRATION_FAILED, "REGISTRATION_FAILED"},
      {PITSEG_FLAG_SENSOR_SILENT, "SENSOR_SILENT"},
      {PITSEG_FLAG_FALLBACK, "FALLBACK"},
      {PITSEG_FLAG_LOW_COVERAGE, "LOW_COVERAGE"},
      {PITSEG_FLAG_FRAME_INCOMPLETE, "FRAME_INCOMPLETE"},
      {PITSEG_FLAG_NAV_LATE, "NAV_LATE"},
      {PITSEG_FLAG_MAP_ERROR, "MAP_ERROR"},
      {PITSEG_FLAG_DEADLINE_MISS, "DEADLINE_MISS"},
      {PITSEG_FLAG_FRAMES_LOST, "FRAMES_LOST"},
      {PITSEG_FLAG_NAV_SILENT, "NAV_SILENT"},
      {PITSEG_FLAG_INPUT_ENDED, "INPUT_ENDED"},
      {PITSEG_FLAG_STOPPING, "STOPPING"},
  };
  std::string s;
  for (const auto& [bit, name] : kNames) {
    if ((flags & bit) == 0) continue;
    if (!s.empty()) s += ',';
    s += name;
  }
  return s.empty() ? std::string(none) : s;
}

}  // namespace pitseg::drivers::publish
