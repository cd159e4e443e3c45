#pragma once
/// @file
/// Writes a run's navigation epochs as the CGI-610 outputs them: nav.gpchc (raw serial bytes,
/// $GPCHC sentences with CR LF) and nav.candump.log (the same epochs as CAN frames, candump -l),
/// using the drivers' encoders (drivers/cgi610/encoder.hpp, can_encoder.hpp).

#include <string>
#include <vector>

#include "pitseg/core/rig.hpp"
#include "pitseg/sim/nav_model.hpp"
#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

/// Writes dir/nav.gpchc (and dir/nav.candump.log when spec.write_can). Returns the number of
/// CAN frames written. Throws std::runtime_error naming the file on failure.
std::size_t write_nav(const std::vector<NavEpoch>& epochs, const NavSpec& spec,
                      const core::Rig& rig, const std::string& dir);

}  // namespace pitseg::sim
