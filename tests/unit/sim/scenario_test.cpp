// Scenario files: a valid file parses into the expected structures; bad input is rejected
// with the file, the YAML line and the field.
#include "tagnav/sim/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tagnav/core/error.hpp"

namespace tagnav::sim {
namespace {

using ::testing::HasSubstr;

const std::string kValid = R"(name: test
seed: 3
profile: togashi
road:
  shape: corner
  entry_length_m: 30
  radius_m: 8
  exit_length_m: 15
  lanes: 2
  lane_width_m: 3.5
tags:
  layout: boundaries
  spacing_m: 1.0
  boundaries: edges
vehicle:
  antennas: corners4
motion:
  initial_speed_kmh: 30
  start_lane: 0
  speed:
    - {kind: decelerate, to_kmh: 20, duration_s: 2}
  lane_changes:
    - {start_station_m: 5, to_lane: 1, length_m: 15}
channel:
  shadowing_sigma_db: 3
sensors:
  imu: {rate_hz: 50, gyro_noise_deg_s: 0.5}
)";

Error parse_error(const std::string& text) {
  try {
    (void)parse_scenario(text, "bad.yaml");
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected tagnav::Error";
  return Error("", 0, "", "none");
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) text.replace(p, from.size(), to);
  return text;
}

TEST(Scenario, ParsesAValidFile) {
  const Scenario s = parse_scenario(kValid, "ok.yaml");
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.seed, 3U);
  ASSERT_EQ(s.road.lane_widths_m.size(), 2U);
  ASSERT_EQ(s.vehicle.antennas.size(), 4U);
  EXPECT_DOUBLE_EQ(s.vehicle.antennas[0].x(), 1.75);  // T Table IV: 3.5 m long
  EXPECT_DOUBLE_EQ(s.vehicle.antennas[0].y(), 0.75);  // 1.5 m wide
  EXPECT_NEAR(s.motion.initial_speed_mps, 30 / 3.6, 1e-12);
  ASSERT_EQ(s.motion.lane_changes.size(), 1U);
  EXPECT_DOUBLE_EQ(s.motion.lane_changes[0].to_offset_m, 1.75);
  EXPECT_DOUBLE_EQ(s.motion.start_offset_m, -1.75);
  EXPECT_DOUBLE_EQ(s.channel.shadowing_sigma_db, 3.0);
  EXPECT_DOUBLE_EQ(s.channel.r1_dbm, -70.0);  // from the togashi profile
  EXPECT_DOUBLE_EQ(s.sensors.imu.rate_hz, 50.0);
  EXPECT_NEAR(s.sensors.imu.gyro_noise_radps, 0.5 * 3.14159265358979 / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.groundtruth_rate_hz, 50.0);  // follows the IMU
  ASSERT_EQ(s.tags.size(), 1U);
  EXPECT_DOUBLE_EQ(s.tags[0].boundaries.spacing_m, 1.0);
  // The corner: 30 m straight, a quarter circle of radius 8 m, 15 m straight.
  ASSERT_EQ(s.road.centreline.segments.size(), 3U);
  EXPECT_NEAR(s.road.centreline.segments[1].length_m, 8.0 * 3.14159265358979 / 2.0, 1e-9);
}

TEST(Scenario, EightAntennaPresetIsCornersAndMidSides) {
  const auto a = antenna_preset("corners_midsides8", 3.5, 1.5, 0.5);
  ASSERT_EQ(a.size(), 8U);
  for (const auto& p : a) {
    EXPECT_LE(std::abs(p.x()), 1.75);
    EXPECT_LE(std::abs(p.y()), 0.75);
    EXPECT_DOUBLE_EQ(p.z(), 0.5);
  }
  EXPECT_DOUBLE_EQ(a[5].x(), 0.0);  // middle of the right side
  EXPECT_DOUBLE_EQ(a[5].y(), -0.75);
}

TEST(Scenario, UnknownKeyNamesLineAndField) {
  const Error e = parse_error(replace(kValid, "  shadowing_sigma_db: 3\n",
                                      "  shadowing_sigma_db: 3\n  shadowing_sigmaa: 2\n"));
  EXPECT_EQ(e.where().file, "bad.yaml");
  EXPECT_EQ(e.where().line, 26U);
  EXPECT_EQ(e.where().field, "channel.shadowing_sigmaa");
  EXPECT_THAT(e.what(), HasSubstr("unknown key"));
}

TEST(Scenario, NegativeSpacingIsRejectedAtItsLine) {
  const Error e = parse_error(replace(kValid, "spacing_m: 1.0", "spacing_m: -1.0"));
  EXPECT_EQ(e.where().line, 13U);
  EXPECT_EQ(e.where().field, "tags.spacing_m");
}

TEST(Scenario, AntennaOutsideTheCarIsRejected) {
  const Error e = parse_error(
      replace(kValid, "antennas: corners4", "antennas: [[1.0, 0.2, 0.5], [2.0, 0.0, 0.5]]"));
  EXPECT_EQ(e.where().line, 16U);
  EXPECT_EQ(e.where().field, "vehicle.antennas[1]");
  EXPECT_THAT(e.what(), HasSubstr("outside the car"));
}

TEST(Scenario, LaneChangeBeyondTheRoadIsRejected) {
  const Error lane = parse_error(replace(kValid, "to_lane: 1", "to_lane: 2"));
  EXPECT_EQ(lane.where().line, 23U);
  EXPECT_EQ(lane.where().field, "motion.lane_changes[0].to_lane");
  EXPECT_THAT(lane.what(), HasSubstr("beyond the road"));
  const Error station = parse_error(replace(kValid, "start_station_m: 5,", "start_station_m: 55,"));
  EXPECT_EQ(station.where().line, 23U);
  EXPECT_THAT(station.what(), HasSubstr("beyond the end"));
}

TEST(Scenario, RoadLongerThanTheLimitIsRejectedAtItsShape) {
  // Fuzzing (scenario_yaml, session 9) found entry_length_m: 2.5e41 reaching the centreline's
  // grid, whose cell count then overflowed (UB). A road beyond 500 km is an input error.
  const Error e = parse_error(
      replace(kValid, "entry_length_m: 30", "entry_length_m: 251111111111111111111111"));
  EXPECT_EQ(e.where().file, "bad.yaml");
  EXPECT_EQ(e.where().line, 5U);
  EXPECT_EQ(e.where().field, "road.shape");
  EXPECT_THAT(e.what(), HasSubstr("at most 500 km"));
  const Error arc = parse_error(replace(kValid, "radius_m: 8", "radius_m: 4e5"));  // 628 km
  EXPECT_THAT(arc.what(), HasSubstr("at most 500 km"));
  EXPECT_NO_THROW((void)parse_scenario(replace(kValid, "entry_length_m: 30", "entry_length_m: 4e4"),
                                       "long.yaml"));
}

TEST(Scenario, PresetAntennasAboveTheCarAreRejectedAtTheirHeight) {
  // Fuzzing (scenario_yaml, session 15) found a vehicle without `antennas:` whose
  // antenna_height_m put the preset above the car: the message asked the absent node its
  // type, and yaml-cpp's InvalidNode escaped instead of a tagnav::Error with its line.
  const Error absent =
      parse_error(replace(kValid, "  antennas: corners4\n", "  antenna_height_m: 5.0\n"));
  EXPECT_EQ(absent.where().file, "bad.yaml");
  EXPECT_EQ(absent.where().line, 16U);
  EXPECT_EQ(absent.where().field, "vehicle.antenna_height_m");
  EXPECT_THAT(absent.what(), HasSubstr("outside the car"));
  const Error named = parse_error(
      replace(kValid, "  antennas: corners4\n", "  antennas: corners4\n  antenna_height_m: 5.0\n"));
  EXPECT_EQ(named.where().line, 17U);
  EXPECT_EQ(named.where().field, "vehicle.antenna_height_m");
}

TEST(Scenario, WrongTypesAreRejected) {
  const Error e = parse_error(replace(kValid, "radius_m: 8", "radius_m: eight"));
  EXPECT_EQ(e.where().line, 7U);
  EXPECT_EQ(e.where().field, "road.radius_m");
  EXPECT_THAT(e.what(), HasSubstr("expected a finite number"));
  const Error list =
      parse_error(replace(kValid, "  lane_changes:\n", "  lane_changes: 3\n  unused:\n"));
  EXPECT_EQ(list.where().field, "motion.lane_changes");
}

TEST(Scenario, OptionValidationPointsAtTheYamlLine) {
  const Error e = parse_error(replace(kValid, "gyro_noise_deg_s: 0.5", "gyro_noise_deg_s: -0.5"));
  EXPECT_EQ(e.where().line, 27U);
  EXPECT_EQ(e.where().field, "sensors.imu.gyro_noise_deg_s");
  const Error sigma =
      parse_error(replace(kValid, "shadowing_sigma_db: 3", "shadowing_sigma_db: -3"));
  EXPECT_EQ(sigma.where().line, 25U);
  EXPECT_EQ(sigma.where().field, "channel.shadowing_sigma_db");
}

TEST(Scenario, InvalidYamlAndMissingSections) {
  const Error syntax = parse_error("road: [1, 2\n");
  EXPECT_EQ(syntax.where().file, "bad.yaml");
  EXPECT_THAT(syntax.what(), HasSubstr("invalid YAML"));
  const Error missing = parse_error("name: x\nroad: {shape: straight, length_m: 10}\n");
  EXPECT_THAT(missing.what(), HasSubstr("motion"));
  const Error speed = parse_error(replace(kValid, "to_kmh: 20", "to_kmh: 40"));
  EXPECT_THAT(speed.what(), HasSubstr("below the current speed"));
}

}  // namespace
}  // namespace tagnav::sim
