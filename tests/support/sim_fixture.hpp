#pragma once
// Test helpers for the simulator: shipped scenarios made cheap (coarser terrain, a small view
// margin, short drives), the shipped rig, temporary folders and file hashes.

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/sim/scenario.hpp"

namespace pitseg::test {

inline std::string scenario_path(const std::string& name) {
  return std::string(PITSEG_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml";
}

inline std::string rig_path() { return std::string(PITSEG_SOURCE_DIR) + "/config/rig.yaml"; }

/// A shipped scenario with a terrain small enough for a unit test.
inline sim::Scenario small_scenario(const std::string& name, double duration_s,
                                    double cell = 0.2, double margin = 70.0) {
  sim::Scenario s = sim::load_scenario(scenario_path(name));
  s.world.cell_m = cell;
  s.world.view_margin_m = margin;
  s.duration_s = duration_s;
  s.survey_duration_s = duration_s;
  return s;
}

inline core::Rig shipped_rig() { return config::load_rig(rig_path()); }

inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// FNV-1a of a file's bytes (0 when missing).
inline std::uint64_t file_hash(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return 0;
  std::uint64_t h = 1469598103934665603ULL;
  char buf[65536];
  while (f) {
    f.read(buf, sizeof buf);
    for (std::streamsize i = 0; i < f.gcount(); ++i) {
      h = (h ^ static_cast<std::uint8_t>(buf[i])) * 1099511628211ULL;
    }
  }
  return h;
}

/// Hash over every file of a folder tree, in path order.
inline std::uint64_t tree_hash(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  std::uint64_t h = 0;
  for (const auto& f : files) {
    h = h * 31 + file_hash(f) + std::filesystem::relative(f, dir).string().size();
  }
  return h;
}

/// A fresh temporary folder, removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(std::filesystem::temp_directory_path() /
              ("pitseg_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace pitseg::test
