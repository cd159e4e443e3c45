#include "pitseg/drivers/can/candump.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace pitseg::drivers::can {

namespace {

int hex(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parse_hex(std::string_view s, std::uint32_t& out) noexcept {
  std::uint32_t v = 0;
  for (const char c : s) {
    const int d = hex(c);
    if (d < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  out = v;
  return !s.empty();
}

bool parse_dec(std::string_view s, std::uint64_t& out) noexcept {
  std::uint64_t v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  out = v;
  return !s.empty();
}

bool space(char c) noexcept { return c == ' ' || c == '\t'; }

// Interface names as the kernel prints them: printable ASCII, no spaces.
bool printable_name(std::string_view s) noexcept {
  return std::all_of(s.begin(), s.end(), [](char c) { return c > ' ' && c < 0x7F; });
}

// Whole seconds whose nanoseconds still fit a signed 64-bit stamp (year 2262).
constexpr std::uint64_t kMaxStampSeconds = 9'223'372'035;

// Next whitespace-separated token of s from pos.
std::string_view token(std::string_view s, std::size_t& pos) noexcept {
  while (pos < s.size() && space(s[pos])) ++pos;
  const std::size_t start = pos;
  while (pos < s.size() && !space(s[pos])) ++pos;
  return s.substr(start, pos - start);
}

// Hex byte pairs with optional '.' separators; stops at '_' or the end.
bool parse_data(std::string_view s, std::size_t max, CanFrame& f, std::string_view& rest) noexcept {
  std::size_t n = 0, i = 0;
  while (i < s.size() && s[i] != '_') {
    if (s[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= s.size() || n == max) return false;
    const int hi = hex(s[i]), lo = hex(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    f.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    i += 2;
  }
  f.len = static_cast<std::uint8_t>(n);
  rest = s.substr(i);
  return true;
}

// `_<dlc>`: a raw DLC 9..F after 8 data bytes (accepted, not kept).
bool parse_len8_dlc(std::string_view rest, std::size_t len) noexcept {
  if (rest.empty()) return true;
  if (rest.size() != 2 || rest[0] != '_' || len != kMaxClassicLen) return false;
  const int d = hex(rest[1]);
  return d >= 9 && d <= 15;
}

}  // namespace

const char* to_string(CandumpLine l) noexcept {
  switch (l) {
    case CandumpLine::kFrame: return "frame";
    case CandumpLine::kComment: return "comment";
    case CandumpLine::kEmpty: return "empty";
    case CandumpLine::kMalformed: return "malformed";
    case CandumpLine::kUnsupported: return "unsupported (CAN XL)";
  }
  return "?";
}

CandumpLine parse_candump_line(std::string_view line, CanFrame& out) noexcept {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  std::size_t first = 0;
  while (first < line.size() && space(line[first])) ++first;
  if (first == line.size()) return CandumpLine::kEmpty;
  if (line[0] != '(') return CandumpLine::kComment;
  const std::size_t close = line.find(')');
  if (close == std::string_view::npos) return CandumpLine::kMalformed;
  const std::string_view stamp = line.substr(1, close - 1);
  const std::size_t dot = stamp.find('.');
  if (dot == std::string_view::npos) return CandumpLine::kMalformed;
  const std::string_view sec_s = stamp.substr(0, dot);
  const std::string_view frac_s = stamp.substr(dot + 1);
  std::uint64_t sec = 0, frac = 0;
  if (sec_s.size() > 12 || !parse_dec(sec_s, sec) || !parse_dec(frac_s, frac) ||
      (frac_s.size() != 6 && frac_s.size() != 9) || sec > kMaxStampSeconds) {
    return CandumpLine::kMalformed;
  }
  std::size_t pos = close + 1;
  if (pos < line.size() && !space(line[pos])) return CandumpLine::kMalformed;
  const std::string_view ifname = token(line, pos);
  const std::string_view frame = token(line, pos);  // anything after it is ignored
  if (ifname.empty() || ifname.size() >= kIfNameLen || !printable_name(ifname) || frame.empty()) {
    return CandumpLine::kMalformed;
  }

  CanFrame f;
  f.stamp_ns = static_cast<std::int64_t>(sec * 1'000'000'000 + (frac_s.size() == 6 ? frac * 1000 : frac));
  f.set_interface_name(ifname);
  const std::size_t hash = frame.find('#');
  if (hash == std::string_view::npos) return CandumpLine::kMalformed;
  const std::string_view id_s = frame.substr(0, hash);
  std::uint32_t id = 0;
  if (!parse_hex(id_s, id)) return CandumpLine::kMalformed;
  std::string_view body = frame.substr(hash + 1);
  if (id_s.size() == 3) {
    if (id > kSffMask) return CandumpLine::kMalformed;
    f.id = id;
  } else if (id_s.size() == 8) {
    if ((id & kErrFlag) != 0) {
      f.error = true;
    } else {
      f.extended = true;
    }
    if ((id & ~(kEffMask)) != 0 && (id & ~kEffMask) != kErrFlag) return CandumpLine::kMalformed;
    f.id = id & kEffMask;
  } else if (id_s.size() == 5 && body.find('#') != std::string_view::npos) {
    return CandumpLine::kUnsupported;  // CAN XL: <vcid2><prio3>#<flags>:<sdt>:<af>#<data>
  } else {
    return CandumpLine::kMalformed;
  }

  std::string_view rest;
  if (!body.empty() && body[0] == '#') {  // CAN FD
    if (f.error || body.size() < 2) return CandumpLine::kMalformed;
    const int flags = hex(body[1]);
    if (flags < 0) return CandumpLine::kMalformed;
    f.fd = true;
    f.fd_flags = static_cast<std::uint8_t>(flags & (kFdBrs | kFdEsi));
    if (!parse_data(body.substr(2), kMaxFdLen, f, rest) || !rest.empty()) return CandumpLine::kMalformed;
  } else if (!body.empty() && (body[0] == 'R' || body[0] == 'r')) {
    if (f.error) return CandumpLine::kMalformed;
    f.rtr = true;
    rest = body.substr(1);
    if (!rest.empty() && rest[0] != '_') {
      const int n = hex(rest[0]);
      if (n < 0 || n > 8) return CandumpLine::kMalformed;
      f.len = static_cast<std::uint8_t>(n);
      rest.remove_prefix(1);
    }
    if (!rest.empty() && (rest.size() != 2 || rest[0] != '_' || hex(rest[1]) < 9)) {
      return CandumpLine::kMalformed;
    }
  } else {
    if (!parse_data(body, kMaxClassicLen, f, rest) || !parse_len8_dlc(rest, f.len)) {
      return CandumpLine::kMalformed;
    }
  }
  out = f;
  return CandumpLine::kFrame;
}

std::string format_candump_line(const CanFrame& f, std::string_view ifname, bool nanoseconds) {
  const std::string_view name = !ifname.empty() ? ifname
                                : !f.interface_name().empty() ? f.interface_name()
                                                              : std::string_view("can0");
  const std::int64_t ns = f.stamp_ns < 0 ? 0 : f.stamp_ns;
  char head[64];
  if (nanoseconds) {
    std::snprintf(head, sizeof head, "(%010lld.%09lld) ", static_cast<long long>(ns / 1'000'000'000),
                  static_cast<long long>(ns % 1'000'000'000));
  } else {
    std::snprintf(head, sizeof head, "(%010lld.%06lld) ", static_cast<long long>(ns / 1'000'000'000),
                  static_cast<long long>((ns % 1'000'000'000) / 1000));
  }
  std::string s = head;
  s += name;
  char id[16];
  if (f.error) {
    std::snprintf(id, sizeof id, " %08X#", (f.id & kEffMask) | kErrFlag);
  } else if (f.extended) {
    std::snprintf(id, sizeof id, " %08X#", f.id & kEffMask);
  } else {
    std::snprintf(id, sizeof id, " %03X#", f.id & kSffMask);
  }
  s += id;
  static constexpr char kDigits[] = "0123456789ABCDEF";
  if (f.rtr) {
    s += 'R';
    if (f.len > 0) s += kDigits[std::min<unsigned>(f.len, 8)];
    return s;
  }
  if (f.fd) {
    s += '#';
    s += kDigits[f.fd_flags & 0x0F];
  }
  for (const std::uint8_t b : f.payload()) {
    s += kDigits[b >> 4];
    s += kDigits[b & 0x0F];
  }
  return s;
}

std::pair<std::string, std::string> parse_interface_assignment(std::string_view s) {
  const std::size_t eq = s.find('=');
  if (eq == std::string_view::npos || eq == 0 || eq + 1 == s.size() || eq >= kIfNameLen ||
      s.size() - eq - 1 >= kIfNameLen) {
    return {};
  }
  return {std::string(s.substr(eq + 1)), std::string(s.substr(0, eq))};
}

struct CandumpFileSource::Impl {
  CandumpSourceConfig config;
  std::ifstream in;
  std::string line;
  std::string error;
  CanSourceStats stats;
  std::uint64_t bytes = 0;
  bool have_first = false;
  std::int64_t first_ns = 0;
  std::chrono::steady_clock::time_point wall_start;

  void pace(std::int64_t stamp_ns) {
    if (config.speed <= 0.0) return;
    if (!have_first) {
      have_first = true;
      first_ns = stamp_ns;
      wall_start = std::chrono::steady_clock::now();
      return;
    }
    const double offset = static_cast<double>(stamp_ns - first_ns) / config.speed;
    if (offset <= 0) return;
    std::this_thread::sleep_until(wall_start + std::chrono::nanoseconds(static_cast<std::int64_t>(offset)));
  }
};

CandumpFileSource::CandumpFileSource(const CandumpSourceConfig& config)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->in.open(config.path, std::ios::binary);
  if (!impl_->in) throw std::runtime_error("cannot open candump log '" + config.path + "'");
  impl_->line.reserve(256);
}

CandumpFileSource::~CandumpFileSource() = default;
const CanSourceStats& CandumpFileSource::stats() const noexcept { return impl_->stats; }
const std::string& CandumpFileSource::error() const noexcept { return impl_->error; }
std::uint64_t CandumpFileSource::bytes_read() const noexcept { return impl_->bytes; }

ReadStatus CandumpFileSource::next(CanFrame& out, std::chrono::milliseconds /*timeout*/) {
  Impl& s = *impl_;
  while (std::getline(s.in, s.line)) {
    s.bytes += s.line.size() + 1;
    ++s.stats.lines;
    CanFrame f;
    switch (parse_candump_line(s.line, f)) {
      case CandumpLine::kFrame: break;
      case CandumpLine::kComment: ++s.stats.comments; continue;
      case CandumpLine::kEmpty: ++s.stats.empty_lines; continue;
      case CandumpLine::kMalformed: ++s.stats.malformed; continue;
      case CandumpLine::kUnsupported: ++s.stats.unsupported; continue;
    }
    if (!s.config.interface_map.empty()) {
      const auto it = std::find_if(s.config.interface_map.begin(), s.config.interface_map.end(),
                                   [&](const auto& m) { return m.first == f.interface_name(); });
      if (it == s.config.interface_map.end()) {
        ++s.stats.filtered;
        continue;
      }
      f.set_interface_name(it->second);
    }
    s.pace(f.stamp_ns);
    out = f;
    ++s.stats.frames;
    return ReadStatus::kOk;
  }
  if (s.in.bad()) {
    s.error = "read error in candump log '" + s.config.path + "'";
    return ReadStatus::kError;
  }
  return ReadStatus::kEnd;
}

bool looks_like_candump_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open navigation capture");
  std::string line;
  int frames = 0, dollars = 0;
  for (int i = 0; i < 50 && std::getline(in, line); ++i) {
    CanFrame f;
    if (parse_candump_line(line, f) == CandumpLine::kFrame) ++frames;
    if (line.find('$') != std::string::npos) ++dollars;
  }
  return frames > 0 && frames >= dollars;
}

}  // namespace pitseg::drivers::can
