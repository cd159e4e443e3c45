#include "pitseg/sim/nav_writer.hpp"

#include <array>
#include <fstream>
#include <stdexcept>

#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/cgi610/can_encoder.hpp"
#include "pitseg/drivers/cgi610/encoder.hpp"

namespace pitseg::sim {

namespace {
constexpr std::int64_t kCanFrameNs = 250'000;  // ~130 bits at 500 kbit/s, with bus gaps
}  // namespace

std::size_t write_nav(const std::vector<NavEpoch>& epochs, const NavSpec& spec,
                      const core::Rig& rig, const std::string& dir) {
  namespace c6 = drivers::cgi610;
  const std::string path = dir + "/nav.gpchc";
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot create");
  for (const NavEpoch& e : epochs) f << c6::format_gpchc(e.sample);
  if (!f) throw std::runtime_error(path + ": write failed");
  if (!spec.write_can) return 0;

  const std::string can_path = dir + "/nav.candump.log";
  std::ofstream c(can_path, std::ios::binary);
  if (!c) throw std::runtime_error(can_path + ": cannot create");
  c6::CanConfig config;  // protocol v2.0, Intel, ids 0x320.. (the unit's defaults)
  config.leap_seconds = rig.leap_seconds;
  std::array<drivers::can::CanFrame, c6::kMaxCanFramesPerEpoch> frames{};
  std::size_t total = 0;
  for (const NavEpoch& e : epochs) {
    c6::NavSample s = e.sample;
    s.source = c6::NavSource::kCan;
    s.arrival_ns = (s.utc_us + static_cast<std::int64_t>(spec.can_latency_s * 1e6)) * 1000;
    const std::size_t n = c6::encode_can_epoch(s, config, frames);
    for (std::size_t k = 0; k < n; ++k) {
      frames[k].stamp_ns = s.arrival_ns + static_cast<std::int64_t>(k) * kCanFrameNs;
      c << drivers::can::format_candump_line(frames[k], "can0") << '\n';
    }
    total += n;
  }
  if (!c) throw std::runtime_error(can_path + ": write failed");
  return total;
}

}  // namespace pitseg::sim
