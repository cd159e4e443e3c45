#pragma once
/// @file
/// Composite object models in their own frame: x forward, y left, z up, origin on the ground at
/// the centre of the footprint. Sizes follow real mining equipment roughly (docs/simulator.md).

#include "pitseg/sim/primitives.hpp"
#include "pitseg/sim/random.hpp"
#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

/// Rigid haul truck scaled from an ultra-class truck (13 m long, 7.5 m wide, 6.4 m high).
[[nodiscard]] Model make_haul_truck(double length_m);
/// Hydraulic face shovel with its house swung by swing_deg and the bucket near the ground.
[[nodiscard]] Model make_shovel(double swing_deg);
/// Mine pickup (5.3 m) with a buggy-whip mast.
[[nodiscard]] Model make_pickup();
/// 0.7 m traffic cone with retro-reflective bands.
[[nodiscard]] Model make_cone_model();
/// 3 m concrete jersey barrier.
[[nodiscard]] Model make_barrier();
/// Irregular rock (1-3 overlapping ellipsoids) of the given largest dimension, partly buried.
[[nodiscard]] Model make_rock(double size_m, Rng& rng);
/// A standing person (1.75 m) in a hi-vis vest.
[[nodiscard]] Model make_person();
/// The model for a scenario object (rocks draw their shape from rng).
[[nodiscard]] Model make_model(ObjectType type, double size_m, Rng& rng);

}  // namespace pitseg::sim
