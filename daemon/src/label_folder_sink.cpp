#include "label_folder_sink.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace pitseg::daemon::detail {

LabelFolderSink::LabelFolderSink(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error(dir_ + ": cannot create the label folder (" + ec.message() + ")");
  const std::string csv = dir_ + "/frames.csv";
  csv_ = std::fopen(csv.c_str(), "w");
  if (csv_ == nullptr) throw std::runtime_error(csv + ": cannot create (" + std::strerror(errno) + ")");
  std::fputs("frame,stamp_utc_us,points,valid_points,fallback,registration\n", csv_);
  std::fflush(csv_);
}

LabelFolderSink::~LabelFolderSink() {
  if (csv_ != nullptr) std::fclose(csv_);
}

bool LabelFolderSink::write_frame(std::uint64_t frame, std::int64_t stamp_utc_us, std::uint32_t valid_points,
                                  bool fallback, const char* registration,
                                  std::span<const std::uint8_t> labels) noexcept {
  char path[4096];
  std::snprintf(path, sizeof(path), "%s/%06llu.label", dir_.c_str(), static_cast<unsigned long long>(frame));
  std::FILE* f = std::fopen(path, "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(labels.data(), 1, labels.size(), f) == labels.size();
  if (std::fclose(f) != 0 || !ok) return false;
  const int n = std::fprintf(csv_, "%llu,%lld,%zu,%u,%d,%s\n", static_cast<unsigned long long>(frame),
                             static_cast<long long>(stamp_utc_us), labels.size(), valid_points, fallback ? 1 : 0,
                             registration);
  return n > 0 && std::fflush(csv_) == 0;
}

bool LabelFolderSink::write_roi(std::uint64_t frame, std::span<const float> xy) noexcept {
  if (xy.size() < 6) return true;
  char path[4096];
  std::snprintf(path, sizeof(path), "%s/%06llu.roi.csv", dir_.c_str(), static_cast<unsigned long long>(frame));
  std::FILE* f = std::fopen(path, "w");
  if (f == nullptr) return false;
  bool ok = std::fputs("x,y\n", f) >= 0;
  for (std::size_t i = 0; ok && i + 1 < xy.size(); i += 2) {
    ok = std::fprintf(f, "%.4f,%.4f\n", static_cast<double>(xy[i]), static_cast<double>(xy[i + 1])) > 0;
  }
  return std::fclose(f) == 0 && ok;
}

}  // namespace pitseg::daemon::detail
