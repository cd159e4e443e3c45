#pragma once
/// @file
/// A debug picture: a top-down view around the vehicle (terrain and objects coloured by
/// semantic, shaded by height) with one frame's points coloured by their truth class. Not a
/// viewer product; for eyeballing a scenario.

#include <string>

#include "pitseg/sim/simulator.hpp"

namespace pitseg::sim {

/// Writes a PNG of frame `frame` of a run: half_extent metres around the vehicle, px metres per
/// pixel. Throws std::runtime_error when the file cannot be written.
void write_birdseye(const Simulator& sim, RunKind kind, std::size_t frame, const std::string& png,
                    double half_extent = 90.0, double px = 0.15);

}  // namespace pitseg::sim
