// pitseg lidar: report an M1 capture and export a frame.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>

#include "common/export.hpp"
#include "pitseg/commands.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"

namespace pitseg::tools {
namespace {

struct LidarOptions {
  std::string capture;
  std::uint16_t msop_port = drivers::rsm1::kDefaultMsopPort;
  std::uint16_t difop_port = drivers::rsm1::kDefaultDifopPort;
  std::string difop_layout = "none";
  long frame = -1;
  std::string export_path;
  std::string format;
  std::size_t list = 10;
};

// Keeps per-frame summaries and a copy of the frame the user asked for.
class ReportSink : public drivers::rsm1::FrameSink {
 public:
  explicit ReportSink(long wanted) : wanted_(wanted), chosen_(std::make_unique<core::Frame>()) {}
  core::Frame* acquire_frame() noexcept override { return &work_; }
  void frame_ready(core::Frame& f) noexcept override {
    metas.push_back(f.meta);
    points += f.size();
    if (static_cast<long>(metas.size()) - 1 == wanted_) {
      chosen_->resize(f.size());
      auto copy = [](auto src, auto dst) { std::copy(src.begin(), src.end(), dst.begin()); };
      copy(f.x(), chosen_->x());
      copy(f.y(), chosen_->y());
      copy(f.z(), chosen_->z());
      copy(f.intensity(), chosen_->intensity());
      copy(f.time_us(), chosen_->time_us());
      copy(f.valid(), chosen_->valid());
      copy(f.return_num(), chosen_->return_num());
      chosen_->meta = f.meta;
      have_chosen = true;
    }
  }
  std::vector<core::FrameMeta> metas;
  std::uint64_t points = 0;
  bool have_chosen = false;
  const core::Frame& chosen() const { return *chosen_; }

 private:
  long wanted_;
  core::Frame work_;
  std::unique_ptr<core::Frame> chosen_;
};

std::string format_utc(std::int64_t us) {
  const std::time_t s = us / 1'000'000;
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%06lldZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<long long>(us % 1'000'000));
  return buf;
}

void print_counter(const char* name, std::uint64_t v) {
  if (v != 0) std::printf("  %-34s %llu\n", name, static_cast<unsigned long long>(v));
}

int run_lidar(const LidarOptions& o) {
  const auto layout = drivers::rsm1::parse_difop_layout(o.difop_layout);
  if (!layout) throw std::invalid_argument("--difop-layout must be none, A, B or C");
  drivers::rsm1::ReceiverConfig rc;
  rc.msop_port = o.msop_port;
  rc.difop_port = o.difop_port;
  rc.difop_layout = *layout;
  ReportSink sink(o.frame);
  drivers::rsm1::Receiver receiver(rc, sink);
  drivers::net::PcapSource source({o.capture, {o.msop_port, o.difop_port}, 0.0});
  drivers::net::Datagram d;
  while (source.next(d, std::chrono::milliseconds(0)) == drivers::net::ReadStatus::kOk) {
    receiver.on_datagram(d);
  }
  receiver.flush();

  const auto& rs = receiver.stats();
  const auto& as = receiver.assembler_stats();
  const auto& ss = source.stats();
  std::printf("capture   %s\n", o.capture.c_str());
  std::printf("filter    %s\n", source.filter().empty() ? "(none)" : source.filter().c_str());
  if (!source.error().empty()) std::printf("warning   %s\n", source.error().c_str());
  std::uint64_t valid = 0;
  for (const auto& m : sink.metas) valid += m.valid_points;
  std::printf("\nframes %zu   points %llu   valid points %llu   MSOP packets %llu   DIFOP %llu\n",
              sink.metas.size(), static_cast<unsigned long long>(sink.points),
              static_cast<unsigned long long>(valid), static_cast<unsigned long long>(rs.msop),
              static_cast<unsigned long long>(rs.difop));
  if (!sink.metas.empty()) {
    const auto& first = sink.metas.front();
    const auto& last = sink.metas.back();
    std::printf("time      %s .. %s (%.3f s)\n", format_utc(first.stamp_utc_us).c_str(),
                format_utc(last.last_point_utc_us).c_str(),
                static_cast<double>(last.last_point_utc_us - first.stamp_utc_us) * 1e-6);
    std::printf("mode      return %s, time sync %s, lidar type 0x%02X\n",
                core::to_string(last.return_mode), core::to_string(last.sync_mode),
                last.lidar_type);
    int tmin = first.temperature_c, tmax = first.temperature_c;
    for (const auto& m : sink.metas) {
      tmin = std::min<int>(tmin, m.temperature_c);
      tmax = std::max<int>(tmax, m.temperature_c);
    }
    std::printf("temp      %d .. %d °C\n", tmin, tmax);
  }
  if (receiver.difop()) {
    const auto& di = *receiver.difop();
    std::printf("DIFOP     sensor %s -> host %s, MAC %s, MSOP port %u, DIFOP port %u, "
                "frame rate setting %u\n",
                drivers::rsm1::format_ip(di.sensor_ip).c_str(),
                drivers::rsm1::format_ip(di.host_ip).c_str(),
                drivers::rsm1::format_mac(di.mac).c_str(), di.msop_port, di.difop_port,
                di.frame_rate);
    if (di.details) {
      const auto& dd = *di.details;
      std::printf("          layout %s%s: PL %s PS %s", drivers::rsm1::to_string(di.layout),
                  dd.plausible ? "" : " (IMPLAUSIBLE: probably the wrong layout)",
                  drivers::rsm1::format_hex(dd.pl_version).c_str(),
                  drivers::rsm1::format_hex(dd.ps_version).c_str());
      if (dd.serial) std::printf(" SN %s", drivers::rsm1::format_hex(*dd.serial).c_str());
      std::printf(" return 0x%02X sync 0x%02X/%u time %s\n", dd.return_mode, dd.sync_mode,
                  dd.sync_status, format_utc(dd.current_time_us).c_str());
    }
  } else {
    std::printf("DIFOP     none seen\n");
  }
  std::printf("\npackets (all frames): lost %llu  late %llu  duplicate %llu  late-dropped %llu\n",
              static_cast<unsigned long long>(as.packets_missing),
              static_cast<unsigned long long>(as.late),
              static_cast<unsigned long long>(as.duplicates),
              static_cast<unsigned long long>(as.late_dropped));
  std::printf("\n%6s  %-27s %7s %5s %5s %4s %4s %5s  %s\n", "frame", "first packet (UTC)",
              "valid", "pkts", "lost", "late", "dup", "temp", "flags");
  const std::size_t n = sink.metas.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (i == o.list && n > 2 * o.list) {
      std::printf("%6s  ... %zu frames ...\n", "", n - 2 * o.list);
      i = n - o.list;
    }
    const auto& m = sink.metas[i];
    std::printf("%6llu  %-27s %7u %5u %5u %4u %4u %5d  %s%s\n",
                static_cast<unsigned long long>(m.sequence), format_utc(m.stamp_utc_us).c_str(),
                m.valid_points, m.packets_received, m.packets_missing, m.packets_late,
                m.packets_duplicate, m.temperature_c, m.complete ? "complete" : "INCOMPLETE",
                m.partial_start ? " partial-start" : "");
  }
  std::printf("\nanomalies (counted and survived):\n");
  print_counter("link/IP: truncated records", ss.truncated);
  print_counter("link/IP: not IPv4", ss.not_ipv4);
  print_counter("link/IP: not UDP", ss.not_udp);
  print_counter("link/IP: bad header", ss.bad_header);
  print_counter("IPv4 fragments", ss.fragments);
  print_counter("IPv4 datagrams reassembled", ss.reassembled);
  print_counter("IPv4 fragments dropped", ss.reassembly_dropped);
  print_counter("UDP to other ports", rs.other_port + ss.other_port);
  print_counter("MSOP wrong length", rs.msop_wrong_length);
  print_counter("MSOP wrong magic", rs.msop_wrong_magic);
  print_counter("DIFOP on the MSOP port", rs.msop_is_difop);
  print_counter("DIFOP wrong length", rs.difop_wrong_length);
  print_counter("DIFOP wrong magic", rs.difop_wrong_magic);
  print_counter("MSOP on the DIFOP port", rs.difop_is_msop);
  print_counter("DIFOP layout implausible", rs.difop_implausible);
  print_counter("lidar type not 0x10", rs.lidar_type_unexpected);
  print_counter("microseconds > 999999", rs.bad_micros);
  print_counter("psn 0 or out of range", as.bad_psn);
  print_counter("off the frame's timeline (corrupt psn/time/mode)", as.inconsistent);
  print_counter("rewinds", as.rewinds);
  print_counter("forward jumps > window", as.jumps);
  print_counter("return-mode changes", as.mode_changes);
  print_counter("sensor time gaps", as.time_gaps);
  print_counter("sensor clock jumps", as.clock_jumps);
  print_counter("sensor time went backwards", as.time_backwards);
  print_counter("points out of range", as.points_out_of_range);
  print_counter("points with implausible angles", as.points_implausible);

  if (!o.export_path.empty()) {
    if (o.frame < 0) throw std::invalid_argument("--export needs --frame N");
    if (!sink.have_chosen) {
      throw std::invalid_argument("frame " + std::to_string(o.frame) + " is not in the capture (" +
                                  std::to_string(n) + " frames)");
    }
    auto fmt = o.format.empty() ? format_from_path(o.export_path) : parse_point_format(o.format);
    if (!fmt) throw std::invalid_argument("cannot tell the export format: use --format pcd|csv|kitti");
    write_points(o.export_path, *fmt, sink.chosen().view());
    std::printf("\nwrote frame %ld (%zu points, %u valid) to %s\n", o.frame, sink.chosen().size(),
                sink.chosen().meta.valid_points, o.export_path.c_str());
  }
  return 0;
}

}  // namespace

void add_lidar_command(CLI::App& app) {
  auto opts = std::make_shared<LidarOptions>();
  CLI::App* cmd = app.add_subcommand(
      "lidar", "Report an RS-LiDAR-M1 capture (frames, points, loss, DIFOP) and export a frame");
  cmd->add_option("capture", opts->capture, "pcap/pcapng file with MSOP/DIFOP traffic")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--msop-port", opts->msop_port, "MSOP destination port")->capture_default_str();
  cmd->add_option("--difop-port", opts->difop_port, "DIFOP destination port")->capture_default_str();
  cmd->add_option("--difop-layout", opts->difop_layout,
                  "decode DIFOP bytes 28.. as layout none|A|B|C (spec 4.2)")
      ->capture_default_str();
  cmd->add_option("--frame", opts->frame, "frame number (0-based) to export");
  cmd->add_option("--export", opts->export_path, "write the chosen frame to this file");
  cmd->add_option("--format", opts->format,
                  "export format pcd|csv|kitti (default: from the file extension)");
  cmd->add_option("--list", opts->list, "frames listed at the start and end of the table")
      ->capture_default_str();
  cmd->callback([opts]() {
    if (run_lidar(*opts) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace pitseg::tools
