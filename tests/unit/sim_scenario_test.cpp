// Scenario YAML: the shipped files load with the values they state, defaults fill the rest,
// the survey inherits the live drive, and every bad input names file, line and field.
#include <gtest/gtest.h>

#include "pitseg/sim/scenario.hpp"
#include "support/sim_fixture.hpp"

namespace pitseg::sim {
namespace {

constexpr const char* kMinimal = R"(name: t
roads:
  - id: a
    segments: [{length_m: 100}]
live:
  route: [{road: a}]
)";

TEST(SimScenario, ShippedScenariosLoad) {
  for (const char* name : {"straight_haul", "intersection_ramp", "narrow_curves", "perturbed_nav"}) {
    const Scenario s = load_scenario(test::scenario_path(name));
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.roads.empty());
    EXPECT_FALSE(s.live.route.empty());
    EXPECT_DOUBLE_EQ(s.duration_s, 30.0);
    EXPECT_TRUE(validate(s).empty());
  }
  const Scenario s = load_scenario(test::scenario_path("straight_haul"));
  EXPECT_DOUBLE_EQ(s.roads[0].width_m, 25.0);
  EXPECT_EQ(s.roads[0].left.beyond, Beyond::kWall);
  EXPECT_EQ(s.roads[0].right.beyond, Beyond::kDrop);
  EXPECT_DOUBLE_EQ(s.roads[0].right.berm.height_m, 1.8);
  EXPECT_DOUBLE_EQ(s.roads[0].segments[1].grade_pct, 2.5);
  EXPECT_EQ(s.start_utc_us, 1'715'652'000'000'000);
  // The survey copies the live drive and overrides what it states.
  EXPECT_DOUBLE_EQ(s.survey.speed_kmh, 25.0);
  EXPECT_DOUBLE_EQ(s.survey.lane_offset_m, -3.0);
  EXPECT_DOUBLE_EQ(s.survey.shake.roll_deg, s.live.shake.roll_deg);
  ASSERT_EQ(s.survey.route.size(), 1U);
  const Scenario p = load_scenario(test::scenario_path("perturbed_nav"));
  EXPECT_EQ(p.live.nav.errors.size(), 9U);
  EXPECT_TRUE(p.survey.nav.errors.empty()) << "a survey has clean nav unless it says otherwise";
  const Scenario r = load_scenario(test::scenario_path("intersection_ramp"));
  ASSERT_TRUE(r.roads[1].branch.has_value());
  EXPECT_EQ(r.roads[1].branch->road, "main");
  ASSERT_TRUE(r.roads[1].left.level_m.has_value());
  EXPECT_DOUBLE_EQ(*r.roads[1].left.level_m, 0.0);
}

TEST(SimScenario, DefaultsFillWhatIsNotGiven) {
  const Scenario s = parse_scenario(kMinimal, "min.yaml");
  const Scenario d;
  const RoadSpec rd;
  EXPECT_DOUBLE_EQ(s.roads[0].width_m, rd.width_m);
  EXPECT_DOUBLE_EQ(s.roads[0].left.berm.height_m, rd.left.berm.height_m);
  EXPECT_DOUBLE_EQ(s.lidar.range_sigma_m, d.lidar.range_sigma_m);
  EXPECT_DOUBLE_EQ(s.world.cell_m, d.world.cell_m);
  EXPECT_DOUBLE_EQ(s.live.nav.rate_hz, 20.0);
  EXPECT_EQ(s.seed, 1U);
  EXPECT_EQ(s.survey.route.size(), 1U);
}

void expect_error(const std::string& yaml, const std::string& needle) {
  try {
    (void)parse_scenario(yaml, "bad.yaml");
    FAIL() << "no error for:\n" << yaml;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
  }
}

TEST(SimScenario, ErrorsNameFileLineAndField) {
  const std::string base = kMinimal;
  expect_error(base + "lidar:\n  range_sigmaa_m: 0.1\n", "bad.yaml:8: lidar.range_sigmaa_m: unknown field");
  expect_error(base + "lidar:\n  dropout: 2\n", "bad.yaml:8: lidar.dropout: value 2 outside 0 .. 1");
  expect_error(base + "world:\n  cell_m: fine\n", "bad.yaml:8: world.cell_m: expected a number");
  expect_error(base + "duration_s: -3\n", "bad.yaml:7: duration_s");
  expect_error("roads:\n  - id: a\n    segments: [{length_m: 100, radius_m: 5}]\nlive:\n  route: [{road: a}]\n",
               "bad.yaml:3: roads[0].segments[0].radius_m: |radius| must be 0 or >= 20 m");
  expect_error("roads:\n  - id: a\n    left: {beyond: cliff}\n    segments: [{length_m: 10}]\n",
               "bad.yaml:3: roads[0].left.beyond: expected flat | wall | drop, got 'cliff'");
  expect_error(base + "objects:\n  - {type: dinosaur, road: a}\n", "objects[0].type: expected haul_truck_large");
  expect_error(base + "objects:\n  - {type: rock, road: b}\n", "objects[0].road: unknown road 'b'");
  expect_error("roads:\n  - id: a\n    segments: [{length_m: 100}]\nlive:\n  route: [{road: z}]\n",
               "live.route[0].road: unknown road 'z'");
  expect_error("roads:\n  - id: a\n    branch: {road: q}\n    segments: [{length_m: 100}]\nlive:\n  route: [{road: a}]\n",
               "roads[0].branch.road: 'q' is not a road defined earlier");
  expect_error("roads:\n  - id: a\n    segments: [{length_m: 100}]\nlive:\n  route: [{road: a}]\n"
               "  nav:\n    errors: [{kind: bias, value: 1}]\n",
               "bad.yaml:7: live.nav.errors[0].axis: bias and drift need an axis");
  expect_error(base + "live:\n  speed_kmh: 20\n", "bad.yaml:7: live: given twice");
  expect_error(base + "start_utc: yesterday\n", "bad.yaml:7: start_utc");
  expect_error("roads: [1, 2\n", "bad.yaml:");
  EXPECT_THROW((void)load_scenario("/nonexistent/scenario.yaml"), std::runtime_error);
}

TEST(SimScenario, ParsesUtc) {
  EXPECT_EQ(parse_utc("1970-01-01T00:00:00Z"), std::nullopt) << "before GPS time";
  EXPECT_EQ(parse_utc("2024-05-14T02:00:00Z"), 1'715'652'000'000'000);
  EXPECT_EQ(parse_utc("2024-05-14T02:00:00.25Z"), 1'715'652'000'250'000);
  EXPECT_EQ(parse_utc("2024-05-14 02:00:00"), std::nullopt);
}

}  // namespace
}  // namespace pitseg::sim
