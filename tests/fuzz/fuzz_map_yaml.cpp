// A map folder's map.yaml through parse_map_info: any failure must be a std::runtime_error naming
// the file; accepted metadata must be usable by PriorMap as it is (no second, file-less error).
//
// Input: the YAML text.

#include <cmath>
#include <stdexcept>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/config/map_files.hpp"
#include "pitseg/core/map/prior_map.hpp"

namespace {

using namespace pitseg;

constexpr const char* kName = "fuzz/map.yaml";

class NoTiles final : public core::TileLoader {
 public:
  std::string load(core::TileKey /*key*/, std::vector<std::uint8_t>& /*bytes*/) override {
    return "no tiles here";
  }
  [[nodiscard]] std::string name(core::TileKey /*key*/) const override { return "none"; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(fuzz::as_text({data, size}));
  config::MapFolderInfo info;
  try {
    info = config::parse_map_info(text, kName);
  } catch (const std::runtime_error& e) {
    PITSEG_FUZZ_CHECK(std::string(e.what()).rfind(std::string(kName) + ":", 0) == 0);
    return 0;
  }
  const core::MapMetadata& m = info.meta;
  PITSEG_FUZZ_CHECK(m.format_version == core::kMapFormatVersion);
  PITSEG_FUZZ_CHECK(std::isfinite(m.cell_size) && m.cell_size > 0.0F);
  PITSEG_FUZZ_CHECK(std::abs(m.origin.latitude_deg) <= 90.0 && std::abs(m.origin.longitude_deg) <= 180.0);
  PITSEG_FUZZ_CHECK(std::isfinite(m.origin.height_m));
  NoTiles loader;
  core::PriorMap map(m, loader);  // must not throw: the metadata was accepted
  const core::MapUpdate u = map.load_all_near(0.0, 0.0);
  PITSEG_FUZZ_CHECK(u.loaded == 0);
  return 0;
}
