#include "pitseg/config/map_files.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace pitseg::config {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& file, const YAML::Node& n, const std::string& field,
                       const std::string& what) {
  const int line = n.IsDefined() && !n.IsNull() ? n.Mark().line + 1 : 0;
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + field + ": " + what);
}

template <typename T>
T get(const std::string& file, const YAML::Node& parent, const std::string& key) {
  const YAML::Node n = parent[key];
  if (!n) fail(file, parent, key, "missing");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(file, n, key, "wrong type");
  }
}

}  // namespace

MapFolderInfo load_map_info(const std::string& folder) {
  const std::string file = (fs::path(folder) / "map.yaml").string();
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot open (is '" + folder + "' a pitseg map?)");
  std::stringstream text;
  text << in.rdbuf();
  return parse_map_info(text.str(), file);
}

MapFolderInfo parse_map_info(const std::string& yaml_text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw std::runtime_error(file + ": not a mapping");
  if (get<std::string>(file, root, "format") != "pitseg-map") {
    fail(file, root["format"], "format", "expected 'pitseg-map'");
  }
  MapFolderInfo info;
  auto& m = info.meta;
  m.format_version = get<int>(file, root, "format_version");
  if (m.format_version != core::kMapFormatVersion) {
    fail(file, root["format_version"], "format_version",
         "unsupported version " + std::to_string(m.format_version) + " (this build reads " +
             std::to_string(core::kMapFormatVersion) + ")");
  }
  const YAML::Node o = root["origin"];
  if (!o || !o.IsMap()) fail(file, root, "origin", "missing");
  m.origin.latitude_deg = get<double>(file, o, "latitude_deg");
  m.origin.longitude_deg = get<double>(file, o, "longitude_deg");
  m.origin.height_m = get<double>(file, o, "height_m");
  if (!(std::abs(m.origin.latitude_deg) <= 90.0)) {
    fail(file, o["latitude_deg"], "origin.latitude_deg", "outside -90..90");
  }
  if (!(std::abs(m.origin.longitude_deg) <= 180.0)) {
    fail(file, o["longitude_deg"], "origin.longitude_deg", "outside -180..180");
  }
  if (!std::isfinite(m.origin.height_m)) fail(file, o["height_m"], "origin.height_m", "not finite");
  m.cell_size = get<float>(file, root, "cell_size_m");
  if (!(m.cell_size > 0.01F && m.cell_size < 10.0F)) {
    fail(file, root["cell_size_m"], "cell_size_m", "outside 0.01..10");
  }
  m.tile_cells = get<std::uint32_t>(file, root, "tile_cells");
  if (m.tile_cells < 4 || m.tile_cells > 4096 || (m.tile_cells & (m.tile_cells - 1)) != 0) {
    fail(file, root["tile_cells"], "tile_cells", "not a power of two in 4..4096");
  }
  const YAML::Node tiles = root["tiles"];
  if (!tiles || !tiles.IsSequence()) fail(file, root, "tiles", "missing list");
  for (const auto& t : tiles) {
    if (!t.IsSequence() || t.size() != 2) fail(file, t, "tiles", "expected [tx, ty]");
    try {
      m.tiles.push_back({t[0].as<std::int32_t>(), t[1].as<std::int32_t>()});
    } catch (const YAML::Exception&) {
      fail(file, t, "tiles", "expected [tx, ty] of 32-bit integers");
    }
  }
  try {
    if (const YAML::Node ins = root["inputs"]) {
      for (const auto& s : ins) info.inputs.push_back(s.as<std::string>());
    }
  } catch (const YAML::Exception&) {
    fail(file, root["inputs"], "inputs", "expected a list of names");
  }
  try {
    if (const YAML::Node b = root["build"]) {
      for (const auto& kv : b) info.build[kv.first.as<std::string>()] = kv.second.as<std::string>();
    }
  } catch (const YAML::Exception&) {
    fail(file, root["build"], "build", "expected a mapping of names to text");
  }
  return info;
}

void save_map_info(const std::string& folder, const MapFolderInfo& info) {
  fs::create_directories(fs::path(folder) / "tiles");
  const std::string file = (fs::path(folder) / "map.yaml").string();
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "format" << YAML::Value << "pitseg-map";
  e << YAML::Key << "format_version" << YAML::Value << info.meta.format_version;
  e << YAML::Key << "origin" << YAML::Value << YAML::BeginMap << YAML::Precision(12);
  e << YAML::Key << "latitude_deg" << YAML::Value << info.meta.origin.latitude_deg;
  e << YAML::Key << "longitude_deg" << YAML::Value << info.meta.origin.longitude_deg;
  e << YAML::Key << "height_m" << YAML::Value << info.meta.origin.height_m;
  e << YAML::EndMap;
  e << YAML::Key << "cell_size_m" << YAML::Value << info.meta.cell_size;
  e << YAML::Key << "tile_cells" << YAML::Value << info.meta.tile_cells;
  e << YAML::Key << "layers" << YAML::Value << YAML::Flow
    << std::vector<std::string>{"ground_plane", "ground_var", "ground_count", "count", "z_min",
                                "z_max", "class", "flags", "mean", "cov", "boundary_points"};
  e << YAML::Key << "tiles" << YAML::Value << YAML::BeginSeq;
  for (const auto& t : info.meta.tiles) e << YAML::Flow << std::vector<std::int32_t>{t.tx, t.ty};
  e << YAML::EndSeq;
  e << YAML::Key << "inputs" << YAML::Value << info.inputs;
  e << YAML::Key << "build" << YAML::Value << info.build;
  e << YAML::EndMap;
  std::ofstream out(file);
  out << "# pitseg prior map (docs/formats.md). Tiles are in tiles/.\n" << e.c_str() << "\n";
  if (!out) throw std::runtime_error(file + ": cannot write");
}

std::string tile_path(const std::string& folder, core::TileKey key) {
  return (fs::path(folder) / "tiles" /
          ("tile_" + std::to_string(key.tx) + "_" + std::to_string(key.ty) + ".bin"))
      .string();
}

void write_tile(const std::string& folder, const core::MapTile& tile) {
  const std::string path = tile_path(folder, tile.key);
  fs::create_directories(fs::path(path).parent_path());
  const auto bytes = core::encode_tile(tile);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error(path + ": cannot write tile");
}

std::string FileTileLoader::name(core::TileKey key) const { return tile_path(folder_, key); }

std::string FileTileLoader::load(core::TileKey key, std::vector<std::uint8_t>& bytes) {
  const std::string path = tile_path(folder_, key);
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "missing tile file";
  const auto size = in.tellg();
  if (size < 0) return "cannot read tile file";
  bytes.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) return "cannot read tile file";
  return "";
}

}  // namespace pitseg::config
