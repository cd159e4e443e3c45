// pitsegd's YAML configuration: the shipped file is the defaults, every field round-trips, and
// every kind of mistake is an error naming the file, the line and the field.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "pitseg/config/daemon_config.hpp"

namespace pitseg::config {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The message of the error parsing text raises ("" when none).
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    (void)parse_daemon_config(text, "test.yaml", sets);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(DaemonConfig, ShippedFileIsTheDefaultsExactly) {
  const std::string shipped = slurp(std::string(PITSEG_SOURCE_DIR) + "/config/pitsegd.yaml");
  ASSERT_FALSE(shipped.empty());
  EXPECT_EQ(shipped, format_daemon_config(DaemonConfig{}))
      << "regenerate it: build/daemon/pitsegd --print-config > config/pitsegd.yaml";
  const LoadedConfig c = parse_daemon_config(shipped, "pitsegd.yaml");
  EXPECT_EQ(format_daemon_config(c.config), format_daemon_config(DaemonConfig{}));
  // Every field is in the file, once.
  for (const std::string& f : daemon_config_fields()) {
    const std::string key = f.substr(f.rfind('.') == std::string::npos ? 0 : f.rfind('.') + 1) + ":";
    EXPECT_NE(shipped.find(key), std::string::npos) << f;
    EXPECT_TRUE(c.origin.count(f) == 1) << f << " not read from the file";
  }
}

TEST(DaemonConfig, SegmenterDefaultsAreTheCores) {
  const core::SegmenterConfig a = to_segmenter_config(SegmenterSettings{});
  const core::SegmenterConfig b;
  EXPECT_EQ(a.deskew, b.deskew);
  EXPECT_EQ(a.use_roi, b.use_roi);
  EXPECT_EQ(a.use_registration, b.use_registration);
  EXPECT_EQ(a.registration.stage2, b.registration.stage2);
  EXPECT_EQ(a.use_fallback, b.use_fallback);
  EXPECT_EQ(a.min_fix, b.min_fix);
  EXPECT_EQ(a.min_coverage, b.min_coverage);
  EXPECT_EQ(a.fallback_min_uncovered, b.fallback_min_uncovered);
  EXPECT_EQ(a.fallback_reach_quantile, b.fallback_reach_quantile);
  EXPECT_EQ(a.fallback_min_unlabelled, b.fallback_min_unlabelled);
  EXPECT_EQ(a.background.k, b.background.k);
  EXPECT_EQ(a.background.frozen, b.background.frozen);
  EXPECT_EQ(a.background.update_rate, b.background.update_rate);
  EXPECT_EQ(a.background.obstacle_margin, b.background.obstacle_margin);
  EXPECT_EQ(a.background.foot_radius, b.background.foot_radius);
  EXPECT_EQ(a.roi.offset, b.roi.offset);
  EXPECT_EQ(a.roi.ahead, b.roi.ahead);
  EXPECT_EQ(a.roi.behind, b.roi.behind);
  EXPECT_EQ(a.roi.side, b.roi.side);
  EXPECT_EQ(a.roi.close_radius, b.roi.close_radius);
  EXPECT_EQ(a.roi.blind_radius, b.roi.blind_radius);
  EXPECT_EQ(a.roi.registration_shrink, b.roi.registration_shrink);
}

TEST(DaemonConfig, ObstacleRulesReachTheCore) {
  const LoadedConfig c = parse_daemon_config(
      "core:\n  segmenter:\n    obstacle_margin_m: 0.2\n    obstacle_foot_radius_m: 0\n", "t.yaml");
  const core::SegmenterConfig s = to_segmenter_config(c.config.core.segmenter);
  EXPECT_EQ(s.background.obstacle_margin, 0.2F);
  EXPECT_EQ(s.background.foot_radius, 0.0F);  // the feet off
}

TEST(DaemonConfig, FallbackSharesReachTheCore) {
  const LoadedConfig c = parse_daemon_config(
      "core:\n  segmenter:\n    fallback_min_uncovered: 0.3\n    fallback_min_unlabelled: 0.02\n", "t.yaml");
  const core::SegmenterConfig s = to_segmenter_config(c.config.core.segmenter);
  EXPECT_EQ(s.fallback_min_uncovered, 0.3F);
  EXPECT_EQ(s.fallback_min_unlabelled, 0.02F);
  EXPECT_THROW((void)parse_daemon_config("core:\n  segmenter:\n    fallback_min_uncovered: 2\n", "t.yaml"),
               std::exception);
}

TEST(DaemonConfig, MapEdgeSettingsReachTheCore) {
  const LoadedConfig c = parse_daemon_config(
      "core:\n  segmenter:\n    continue_sector_deg: 1.5\n    continue_tolerance_m: 0.2\n"
      "    carry_correction_ms: 700\n    continue_lateral_deg: 3.5\n", "t.yaml");
  const core::SegmenterConfig s = to_segmenter_config(c.config.core.segmenter);
  EXPECT_EQ(s.continue_sector_deg, 1.5F);
  EXPECT_EQ(s.continue_lateral_deg, 3.5F);
  EXPECT_EQ(s.continue_tolerance, 0.2F);
  EXPECT_EQ(s.carry_correction_us, 700'000);
  const core::SegmenterConfig d = to_segmenter_config(parse_daemon_config("", "t.yaml").config.core.segmenter);
  EXPECT_EQ(d.continue_sector_deg, core::SegmenterConfig{}.continue_sector_deg);
  EXPECT_EQ(d.continue_lateral_deg, core::SegmenterConfig{}.continue_lateral_deg);
  EXPECT_THROW((void)parse_daemon_config("core:\n  segmenter:\n    continue_sector_deg: 20\n", "t.yaml"),
               std::exception);
  EXPECT_THROW((void)parse_daemon_config("core:\n  segmenter:\n    continue_lateral_deg: -1\n", "t.yaml"),
               std::exception);
}

TEST(DaemonConfig, RoiWindowAndClosingReachTheCore) {
  const LoadedConfig c = parse_daemon_config(
      "core:\n  segmenter:\n    roi_ahead_m: 80\n    roi_behind_m: 20\n    roi_side_m: 30\n"
      "    roi_close_radius_m: 0\n    roi_blind_radius_m: 8\n    registration_shrink_m: 2\n",
      "t.yaml");
  const core::SegmenterConfig s = to_segmenter_config(c.config.core.segmenter);
  EXPECT_EQ(s.roi.ahead, 80.0F);
  EXPECT_EQ(s.roi.behind, 20.0F);
  EXPECT_EQ(s.roi.side, 30.0F);
  EXPECT_EQ(s.roi.close_radius, 0.0F);
  EXPECT_EQ(s.roi.blind_radius, 8.0F);
  EXPECT_EQ(s.roi.registration_shrink, 2.0F);
  EXPECT_THROW((void)parse_daemon_config("core:\n  segmenter:\n    roi_side_m: 1\n", "t.yaml"),
               std::exception);
}

TEST(DaemonConfig, FieldsOverrideTheDefaultsAndRoundTrip) {
  const std::string text = R"(
mode: replay
rig: run/rig.yaml
lidar:
  pcap: run/lidar.pcap
nav:
  source: capture
  capture: run/nav.gpchc
replay:
  speed: 4
core:
  nav_wait_ms: 25
  segmenter:
    min_fix: rtk-fixed
    background_k: 3.5
output:
  shm:
    mode: 0640
    slots: 8
  udp:
    address: 239.1.2.3
realtime:
  core: {priority: 40, cpu: 1}
)";
  const LoadedConfig c = parse_daemon_config(text, "t.yaml");
  EXPECT_EQ(c.config.mode, DaemonMode::kReplay);
  EXPECT_EQ(c.config.lidar.pcap, "run/lidar.pcap");
  EXPECT_EQ(c.config.nav.source, NavSource::kCapture);
  EXPECT_DOUBLE_EQ(c.config.replay.speed, 4.0);
  EXPECT_EQ(c.config.core.nav_wait_ms, 25);
  EXPECT_EQ(c.config.core.segmenter.min_fix, core::NavFix::kRtkFixed);
  EXPECT_FLOAT_EQ(c.config.core.segmenter.background_k, 3.5F);
  EXPECT_EQ(c.config.output.shm.mode, 0640U);
  EXPECT_EQ(c.config.output.shm.slots, 8U);
  EXPECT_EQ(c.config.output.udp.address, "239.1.2.3");
  EXPECT_EQ(c.config.realtime.core.priority, 40);
  EXPECT_EQ(c.config.realtime.core.cpu, 1);
  EXPECT_EQ(c.config.core.period_ms, 100);  // untouched: default
  EXPECT_EQ(c.origin.at("core.nav_wait_ms"), "t.yaml:12");
  // What --print-config writes reads back to the same configuration.
  const std::string printed = format_daemon_config(c.config);
  EXPECT_EQ(format_daemon_config(parse_daemon_config(printed, "printed").config), printed);
}

TEST(DaemonConfig, OverridesFromTheCommandLine) {
  const LoadedConfig c = parse_daemon_config("core:\n  nav_wait_ms: 10\n", "t.yaml",
                                             {"core.nav_wait_ms=30", "output.label_folder=/tmp/x", "map="});
  EXPECT_EQ(c.config.core.nav_wait_ms, 30);
  EXPECT_EQ(c.config.output.label_folder, "/tmp/x");
  EXPECT_EQ(c.config.map, "");
  EXPECT_EQ(c.origin.at("core.nav_wait_ms"), "--set");
  EXPECT_EQ(error_of("", {"core.nav_wait=3"}), "--set: core.nav_wait: unknown field");
  EXPECT_EQ(error_of("", {"core.nav_wait_ms"}), "--set: core.nav_wait_ms: expected field.path=value");
  EXPECT_EQ(error_of("", {"core.nav_wait_ms=x"}),
            "--set: core.nav_wait_ms: expected a whole number 0..1000, got 'x'");
}

TEST(DaemonConfig, ErrorsNameFileLineAndField) {
  EXPECT_EQ(error_of("core:\n  nav_wait: 5\n"), "test.yaml:2: core.nav_wait: unknown field");
  EXPECT_EQ(error_of("mode: live\nbogus: 1\n"), "test.yaml:2: bogus: unknown field");
  EXPECT_EQ(error_of("core:\n  period_ms: fast\n"),
            "test.yaml:2: core.period_ms: expected a whole number 10..10000, got 'fast'");
  EXPECT_EQ(error_of("core:\n  period_ms: 5\n"), "test.yaml:2: core.period_ms: outside 10..10000 (got 5)");
  EXPECT_EQ(error_of("\n\nmode: realtime\n"),
            "test.yaml:3: mode: expected one of live | replay | bench, got 'realtime'");
  EXPECT_EQ(error_of("replay:\n  loop: maybe\n"), "test.yaml:2: replay.loop: expected true or false, got 'maybe'");
  EXPECT_EQ(error_of("replay:\n  speed: -1\n"), "test.yaml:2: replay.speed: outside 0.01..100 (got -1)");
  EXPECT_EQ(error_of("log:\n  level: chatty\n"),
            "test.yaml:2: log.level: expected one of trace | debug | info | warn | error, got 'chatty'");
  EXPECT_EQ(error_of("output:\n  shm:\n    name: [a]\n"), "test.yaml:3: output.shm.name: expected a string");
  EXPECT_EQ(error_of("core: 5\n"), "test.yaml:1: core: expected a mapping");
  EXPECT_EQ(error_of("rig:\n"), "test.yaml:1: rig: no value (write \"\" for an empty string)");
  EXPECT_EQ(error_of("realtime:\n  nav:\n    priority: 120\n"),
            "test.yaml:3: realtime.nav.priority: outside 0..99 (got 120)");
  EXPECT_NE(error_of("core: [1,\n").find("test.yaml:"), std::string::npos);  // YAML syntax: file:line
}

TEST(DaemonConfig, CrossFieldChecksNameTheCause) {
  // Replay without a capture: reported at `mode`'s line, naming the missing field.
  EXPECT_EQ(error_of("rig: r.yaml\n\nmode: replay\nnav:\n  source: none\n"),
            "test.yaml:3: lidar.pcap: replay mode needs the lidar capture (a pcap file)");
  EXPECT_EQ(error_of("mode: bench\nnav:\n  source: socketcan\n"),
            "test.yaml:3: nav.source: bench mode reads nav from serial (a pty) or cannelloni (or none), not socketcan");
  EXPECT_EQ(error_of("output:\n  udp:\n    address: 10.0.0\n"),
            "test.yaml:3: output.udp.address: not an IPv4 address: '10.0.0'");
  EXPECT_EQ(error_of("output:\n  shm:\n    name: pitseg\n"),
            "test.yaml:3: output.shm.name: expected '/name' without further '/', got 'pitseg'");
  // Several problems: all of them, one per line.
  const std::string all = error_of("mode: replay\nnav:\n  source: serial\noutput:\n  shm: {enabled: false}\n  udp: {enabled: false}\n");
  EXPECT_NE(all.find("test.yaml:1: lidar.pcap:"), std::string::npos) << all;
  EXPECT_NE(all.find("\ntest.yaml:3: nav.source: replay mode reads nav from a capture"), std::string::npos) << all;
  EXPECT_NE(all.find("\ntest.yaml:5: output.shm.enabled: no output at all"), std::string::npos) << all;
}

}  // namespace
}  // namespace pitseg::config
