#include "bench/faults.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pitseg::bench {
namespace {

constexpr std::array<FaultKind, 11> kAll = {
    FaultKind::kLoss,       FaultKind::kReorder,    FaultKind::kDuplicate,   FaultKind::kCorrupt,
    FaultKind::kLidarSilent, FaultKind::kClockJump, FaultKind::kNavDropout,  FaultKind::kNavDegrade,
    FaultKind::kNavJump,    FaultKind::kConsumerStop, FaultKind::kTileMissing,
};

constexpr std::size_t kMsopLen = 1210;
constexpr std::array<std::uint8_t, 4> kMsopMagic = {0x55, 0xAA, 0x5A, 0xA5};
constexpr std::size_t kOffSeconds = 10;
constexpr std::size_t kOffMicros = 16;
constexpr double kEarthRadiusM = 6'378'137.0;
constexpr double kSecondsPerWeek = 604'800.0;

bool is_msop(std::span<const std::uint8_t> b) noexcept {
  return b.size() == kMsopLen && b[0] == kMsopMagic[0] && b[1] == kMsopMagic[1] && b[2] == kMsopMagic[2] &&
         b[3] == kMsopMagic[3];
}

double to_double(std::string_view key, std::string_view v) {
  double d = 0.0;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), d);
  if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(d)) {
    throw std::invalid_argument("fault parameter " + std::string(key) + ": not a number: '" + std::string(v) + "'");
  }
  return d;
}

int to_int(std::string_view key, std::string_view v, int lo, int hi) {
  const double d = to_double(key, v);
  if (d < lo || d > hi || d != std::floor(d)) {
    throw std::invalid_argument("fault parameter " + std::string(key) + ": want an integer " + std::to_string(lo) +
                                " .. " + std::to_string(hi) + ", got '" + std::string(v) + "'");
  }
  return static_cast<int>(d);
}

// One number into a short format; the formats are all literals of this file.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
#pragma GCC diagnostic pop

}  // namespace

const char* fault_name(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::kLoss: return "loss";
    case FaultKind::kReorder: return "reorder";
    case FaultKind::kDuplicate: return "duplicate";
    case FaultKind::kCorrupt: return "corrupt";
    case FaultKind::kLidarSilent: return "lidar-silent";
    case FaultKind::kClockJump: return "clock-jump";
    case FaultKind::kNavDropout: return "nav-dropout";
    case FaultKind::kNavDegrade: return "nav-degrade";
    case FaultKind::kNavJump: return "nav-jump";
    case FaultKind::kConsumerStop: return "consumer-stop";
    case FaultKind::kTileMissing: return "tile-missing";
  }
  return "?";
}

std::span<const FaultKind> all_fault_kinds() noexcept { return kAll; }

bool FaultSpec::on_lidar() const noexcept {
  switch (kind) {
    case FaultKind::kLoss:
    case FaultKind::kReorder:
    case FaultKind::kDuplicate:
    case FaultKind::kCorrupt:
    case FaultKind::kLidarSilent:
    case FaultKind::kClockJump: return true;
    default: return false;
  }
}

bool FaultSpec::on_nav() const noexcept {
  return kind == FaultKind::kNavDropout || kind == FaultKind::kNavDegrade || kind == FaultKind::kNavJump;
}

FaultSpec default_fault(FaultKind k, double at_s, double for_s) {
  FaultSpec f;
  f.kind = k;
  f.at_s = at_s;
  f.for_s = for_s;
  if (k == FaultKind::kLoss) f.burst = 10;
  if (k == FaultKind::kReorder) f.depth = 3;
  if (k == FaultKind::kCorrupt) f.percent = 2.0;
  f.text = fault_name(k);
  return f;
}

FaultSpec parse_fault(std::string_view text) {
  const std::size_t colon = text.find(':');
  const std::string_view name = text.substr(0, colon);
  FaultSpec f;
  bool found = false;
  for (const FaultKind k : kAll) {
    if (name == fault_name(k)) {
      f = default_fault(k, 5.0, 3.0);
      found = true;
    }
  }
  if (!found) {
    std::string names;
    for (const FaultKind k : kAll) names += (names.empty() ? "" : ", ") + std::string(fault_name(k));
    throw std::invalid_argument("unknown fault '" + std::string(name) + "' (one of: " + names + ")");
  }
  f.text = std::string(text);
  if (colon == std::string_view::npos) return f;
  std::string_view rest = text.substr(colon + 1);
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view kv = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    const std::size_t eq = kv.find('=');
    if (eq == std::string_view::npos) throw std::invalid_argument("fault parameter '" + std::string(kv) + "': want key=value");
    const std::string_view key = kv.substr(0, eq), v = kv.substr(eq + 1);
    if (key == "at") {
      f.at_s = to_double(key, v);
    } else if (key == "for") {
      f.for_s = to_double(key, v);
    } else if (key == "p") {
      f.percent = to_double(key, v);
      if (f.percent < 0.0 || f.percent > 100.0) throw std::invalid_argument("fault parameter p: want 0 .. 100");
    } else if (key == "burst") {
      f.burst = to_int(key, v, 1, 100'000);
    } else if (key == "depth") {
      f.depth = to_int(key, v, 1, 10'000);
    } else if (key == "bytes") {
      f.bytes = to_int(key, v, 1, 1210);
    } else if (key == "offset") {
      f.offset_s = to_double(key, v);
    } else if (key == "east") {
      f.east_m = to_double(key, v);
    } else if (key == "north") {
      f.north_m = to_double(key, v);
    } else if (key == "fix") {
      f.fix = std::string(v);
      if (f.fix != "single" && f.fix != "dgps" && f.fix != "float" && f.fix != "dr" && f.fix != "none") {
        throw std::invalid_argument("fault parameter fix: single, dgps, float, dr or none");
      }
    } else {
      throw std::invalid_argument("unknown fault parameter '" + std::string(key) + "'");
    }
  }
  if (f.at_s < 0.0 || f.for_s < 0.0) throw std::invalid_argument("fault " + f.text + ": at and for must be >= 0");
  return f;
}

std::string describe(const FaultSpec& f) {
  std::string s = fault_name(f.kind);
  switch (f.kind) {
    case FaultKind::kLoss: s += fmt(" p=%g%%", f.percent) + " burst=" + std::to_string(f.burst); break;
    case FaultKind::kReorder: s += fmt(" p=%g%%", f.percent) + " depth=" + std::to_string(f.depth); break;
    case FaultKind::kDuplicate: s += fmt(" p=%g%%", f.percent); break;
    case FaultKind::kCorrupt: s += fmt(" p=%g%%", f.percent) + " bytes=" + std::to_string(f.bytes); break;
    case FaultKind::kClockJump: s += fmt(" offset=%gs", f.offset_s); break;
    case FaultKind::kNavDegrade: s += " fix=" + f.fix; break;
    case FaultKind::kNavJump: s += fmt(" east=%gm", f.east_m) + fmt(" north=%gm", f.north_m); break;
    default: break;
  }
  if (f.kind == FaultKind::kTileMissing) return s + fmt(", tile under the route at %.1f s", f.at_s);
  return s + fmt(", %.1f", f.at_s) + fmt("..%.1f s", f.end_s());
}

LidarFaultChain::LidarFaultChain(std::vector<FaultSpec> faults, std::uint64_t seed) : rng_(seed) {
  for (auto& f : faults) {
    if (f.on_lidar()) faults_.push_back(std::move(f));
  }
}

void LidarFaultChain::process(Packet p, double t_s, std::vector<Packet>& out) {
  std::uniform_real_distribution<double> u(0.0, 100.0);
  bool drop = false, dup = false;
  int hold = 0;
  for (const FaultSpec& f : faults_) {
    if (!f.active(t_s)) continue;
    switch (f.kind) {
      case FaultKind::kLidarSilent: drop = true; break;
      case FaultKind::kLoss:
        if (burst_left_ > 0) {
          --burst_left_;
          drop = true;
        } else if (u(rng_) < f.percent / f.burst) {
          burst_left_ = f.burst - 1;
          drop = true;
        }
        break;
      case FaultKind::kReorder:
        if (u(rng_) < f.percent) hold = std::max(hold, f.depth);
        break;
      case FaultKind::kDuplicate:
        if (u(rng_) < f.percent) dup = true;
        break;
      case FaultKind::kCorrupt:
        if (u(rng_) < f.percent && !p.bytes.empty()) {
          std::uniform_int_distribution<std::size_t> at(0, p.bytes.size() - 1);
          std::uniform_int_distribution<int> value(0, 255);
          for (int i = 0; i < f.bytes; ++i) p.bytes[at(rng_)] = static_cast<std::uint8_t>(value(rng_));
          ++counts_.corrupted;
        }
        break;
      case FaultKind::kClockJump:
        if (p.msop && shift_msop_time(p.bytes, static_cast<std::int64_t>(std::llround(f.offset_s * 1e6)))) {
          ++counts_.time_shifted;
        }
        break;
      default: break;
    }
  }
  // Packets held back earlier go out once enough later packets passed (this one counts).
  auto release = [&] {
    for (auto it = held_.begin(); it != held_.end();) {
      if (--it->wait <= 0) {
        out.push_back(std::move(it->p));
        it = held_.erase(it);
      } else {
        ++it;
      }
    }
  };
  if (drop) {
    ++counts_.dropped;
    return;
  }
  if (hold > 0) {
    ++counts_.reordered;
    release();
    held_.push_back({std::move(p), hold});
    return;
  }
  if (dup) {
    ++counts_.duplicated;
    out.push_back(p);
  }
  out.push_back(std::move(p));
  release();
}

void LidarFaultChain::flush(std::vector<Packet>& out) {
  for (Held& h : held_) out.push_back(std::move(h.p));
  held_.clear();
}

bool shift_msop_time(std::span<std::uint8_t> b, std::int64_t offset_us) noexcept {
  if (!is_msop(b)) return false;
  std::int64_t s = 0;
  for (std::size_t i = 0; i < 6; ++i) s = (s << 8) | b[kOffSeconds + i];
  std::int64_t us = 0;
  for (std::size_t i = 0; i < 4; ++i) us = (us << 8) | b[kOffMicros + i];
  std::int64_t t = s * 1'000'000 + us + offset_us;
  if (t < 0) t = 0;
  s = t / 1'000'000;
  us = t % 1'000'000;
  for (std::size_t i = 0; i < 6; ++i) b[kOffSeconds + 5 - i] = static_cast<std::uint8_t>((s >> (8 * i)) & 0xFF);
  for (std::size_t i = 0; i < 4; ++i) b[kOffMicros + 3 - i] = static_cast<std::uint8_t>((us >> (8 * i)) & 0xFF);
  return true;
}

std::int64_t msop_time_us(std::span<const std::uint8_t> b) noexcept {
  if (!is_msop(b)) return 0;
  std::int64_t s = 0;
  for (std::size_t i = 0; i < 6; ++i) s = (s << 8) | b[kOffSeconds + i];
  std::int64_t us = 0;
  for (std::size_t i = 0; i < 4; ++i) us = (us << 8) | b[kOffMicros + i];
  return s * 1'000'000 + us;
}

std::uint8_t nmea_checksum(std::string_view body) noexcept {
  std::uint8_t c = 0;
  for (const char ch : body) c = static_cast<std::uint8_t>(c ^ static_cast<std::uint8_t>(ch));
  return c;
}

std::vector<std::string> split_gpchc(std::string_view line) {
  if (line.substr(0, 7) != "$GPCHC,") return {};
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos) return {};
  const std::string_view body = line.substr(1, star - 1);
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = body.find(',', start);
    fields.emplace_back(body.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (fields.size() != 24) return {};
  return fields;
}

std::string join_nmea(const std::vector<std::string>& fields) {
  std::string body;
  for (std::size_t i = 0; i < fields.size(); ++i) body += (i == 0 ? "" : ",") + fields[i];
  char cs[8];
  std::snprintf(cs, sizeof cs, "*%02X\r\n", static_cast<unsigned>(nmea_checksum(body)));
  return "$" + body + cs;
}

std::string gpchc_shift_time(const std::string& line, double shift_s) {
  std::vector<std::string> f = split_gpchc(line);
  if (f.empty()) return line;
  char* end = nullptr;
  const long week0 = std::strtol(f[1].c_str(), &end, 10);
  const double tow0 = std::strtod(f[2].c_str(), &end);
  // Integer centiseconds: no drift over long soaks.
  long long cs = std::llround(tow0 * 100.0) + std::llround(shift_s * 100.0);
  long long week = week0;
  const long long week_cs = static_cast<long long>(kSecondsPerWeek) * 100;
  week += cs / week_cs;
  cs %= week_cs;
  if (cs < 0) {
    cs += week_cs;
    --week;
  }
  char tow[32];
  std::snprintf(tow, sizeof tow, "%lld.%02lld", cs / 100, cs % 100);
  f[1] = std::to_string(week);
  f[2] = tow;
  return join_nmea(f);
}

std::string gpchc_set_fix(const std::string& line, const std::string& fix) {
  std::vector<std::string> f = split_gpchc(line);
  if (f.empty()) return line;
  const unsigned status = static_cast<unsigned>(std::strtoul(f[21].c_str(), nullptr, 16));
  unsigned ins = status & 0x0FU;
  unsigned gnss = 1;
  if (fix == "dgps") gnss = 2;
  if (fix == "float") gnss = 5;
  if (fix == "none") gnss = 0;
  if (fix == "dr") {
    gnss = 0;
    ins = 3;
  }
  char b[8];
  std::snprintf(b, sizeof b, "%X%X", gnss, ins);
  f[21] = b;
  return join_nmea(f);
}

std::string gpchc_offset_position(const std::string& line, double east_m, double north_m) {
  std::vector<std::string> f = split_gpchc(line);
  if (f.empty() || f[12].empty() || f[13].empty()) return line;
  const double lat = std::strtod(f[12].c_str(), nullptr);
  const double lon = std::strtod(f[13].c_str(), nullptr);
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  const double new_lat = lat + north_m / kEarthRadiusM * kDeg;
  const double new_lon = lon + east_m / (kEarthRadiusM * std::cos(lat / kDeg)) * kDeg;
  char b[32];
  std::snprintf(b, sizeof b, "%.8f", new_lat);
  f[12] = b;
  std::snprintf(b, sizeof b, "%.8f", new_lon);
  f[13] = b;
  return join_nmea(f);
}

std::optional<std::string> apply_nav_faults(const std::vector<FaultSpec>& faults, const std::string& line, double t_s) {
  std::string out = line;
  for (const FaultSpec& f : faults) {
    if (!f.active(t_s)) continue;
    switch (f.kind) {
      case FaultKind::kNavDropout: return std::nullopt;
      case FaultKind::kNavDegrade: out = gpchc_set_fix(out, f.fix); break;
      case FaultKind::kNavJump: out = gpchc_offset_position(out, f.east_m, f.north_m); break;
      default: break;
    }
  }
  return out;
}

bool drop_can_frame(const std::vector<FaultSpec>& faults, double t_s) noexcept {
  for (const FaultSpec& f : faults) {
    if (f.kind == FaultKind::kNavDropout && f.active(t_s)) return true;
  }
  return false;
}

std::int64_t clock_offset_us(const std::vector<FaultSpec>& faults, double t_s) noexcept {
  std::int64_t o = 0;
  for (const FaultSpec& f : faults) {
    if (f.kind == FaultKind::kClockJump && f.active(t_s)) o += static_cast<std::int64_t>(std::llround(f.offset_s * 1e6));
  }
  return o;
}

}  // namespace pitseg::bench
