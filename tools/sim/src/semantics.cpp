#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

std::string_view semantic_name(Semantic s) noexcept {
  switch (s) {
    case Semantic::kNone: return "none";
    case Semantic::kRoad: return "road";
    case Semantic::kShoulder: return "shoulder";
    case Semantic::kBenchFloor: return "bench_floor";
    case Semantic::kPuddle: return "puddle";
    case Semantic::kBerm: return "berm";
    case Semantic::kWall: return "wall";
    case Semantic::kPile: return "pile";
    case Semantic::kHaulTruck: return "truck";
    case Semantic::kShovel: return "shovel";
    case Semantic::kLightVehicle: return "light_vehicle";
    case Semantic::kCone: return "cone";
    case Semantic::kBarrier: return "barrier";
    case Semantic::kRock: return "rock";
    case Semantic::kPerson: return "person";
    case Semantic::kDust: return "dust";
  }
  return "unknown";
}

}  // namespace pitseg::sim
