// The format-v2 sensor models of the simulator (ranging radio, GNSS, odometry): GIVEN a
// scenario asking for them, WHEN simulated, THEN the records follow the analytic truth within
// their stated noise, the faults (NLOS, covered sections, outages) appear where asked, the
// files validate, and the sensors are off by default so existing presets do not change.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <string>

#include <unistd.h>

#include "tagnav/io/dataset_io.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::sim {
namespace {

namespace fs = std::filesystem;

// A 200 m straight at 10 m/s with four anchors beside it; every v2 sensor on.
constexpr const char* kScenario = R"(
name: v2_sensors
road: {shape: straight, length_m: 200, lanes: 2, lane_width_m: 3.5}
tags:
  layout: explicit
  tags:
    - {id: 1, position: [20, 10, 3]}
    - {id: 2, position: [60, -10, 3]}
    - {id: 3, position: [100, 10, 3]}
    - {id: 4, position: [140, -10, 3]}
vehicle: {antennas: [[1, 0, 1.2]]}
motion: {initial_speed_mps: 10}
sensors:
  ranges: {present: true, rate_hz: 5, noise_m: 0.2, max_range_m: 40}
  gnss:
    present: true
    rate_hz: 2
    noise_h_m: 1.0
    noise_v_m: 2.0
    velocity: true
    speed_noise_mps: 0.05
    covered: [{start_station_m: 80, end_station_m: 120}]
    outages: [{start_s: 1, duration_s: 1}]
  odometry: {present: true, rate_hz: 20, speed_noise_mps: 0.01, yaw_rate_bias_deg_s: 0.5}
)";

double mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
double rms(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x * x;
  return std::sqrt(sum / static_cast<double>(v.size()));
}

class SensorsV2 : public ::testing::Test {
 protected:
  Scenario scenario_ = parse_scenario(kScenario, "v2.yaml");
  io::Dataset dataset_ = simulate(scenario_, 3);
  Centreline centreline_{scenario_.road.centreline};  // outlives trajectory_ (declared first)
  Trajectory trajectory_{centreline_, scenario_.motion};
};

TEST_F(SensorsV2, RangesFollowTheGeometryWithTheStatedNoise) {
  ASSERT_FALSE(dataset_.ranges.empty());
  const Eigen::Vector3d lever = scenario_.vehicle.antennas[0];
  std::vector<double> residuals;
  for (const auto& r : dataset_.ranges) {
    const TruthState truth = trajectory_.at(r.t);
    const Eigen::Vector3d antenna = truth.position_enu + truth.rotation_body_to_enu() * lever;
    const double distance = (dataset_.tags.find(r.tag_id)->position_enu - antenna).norm();
    EXPECT_LT(distance, 40.0) << "beyond max_range_m";
    EXPECT_EQ(r.sigma_m, 0.2);  // write_sigma: the radio states its noise
    residuals.push_back(r.range_m - distance);
  }
  // Fixed seed, a few hundred ranges: mean within 4 sigma / sqrt(n), RMS within 20 % of 0.2.
  const double n = static_cast<double>(residuals.size());
  EXPECT_GT(n, 100.0);
  EXPECT_NEAR(mean(residuals), 0.0, 4.0 * 0.2 / std::sqrt(n));
  EXPECT_NEAR(rms(residuals), 0.2, 0.04);
  // Within an epoch, tag-id order.
  for (std::size_t i = 1; i < dataset_.ranges.size(); ++i) {
    if (dataset_.ranges[i].t == dataset_.ranges[i - 1].t) {
      EXPECT_GT(dataset_.ranges[i].tag_id, dataset_.ranges[i - 1].tag_id);
    }
  }
}

TEST_F(SensorsV2, NlosReadingsAreNeverShort) {
  Scenario s = scenario_;
  s.sensors.ranges.noise_m = 0.0;
  s.sensors.ranges.write_sigma = false;
  s.sensors.ranges.nlos_probability = 0.3;
  s.sensors.ranges.nlos_bias_mean_m = 2.0;
  s.sensors.ranges.rate_hz = 25.0;  // ~700 ranges
  const io::Dataset d = simulate(s, 3);
  std::size_t long_ones = 0;
  std::vector<double> excess;
  for (const auto& r : d.ranges) {
    const TruthState truth = trajectory_.at(r.t);
    const Eigen::Vector3d antenna =
        truth.position_enu + truth.rotation_body_to_enu() * s.vehicle.antennas[0];
    const double e = r.range_m - (d.tags.find(r.tag_id)->position_enu - antenna).norm();
    EXPECT_GT(e, -1e-9) << "an NLOS path is longer, never shorter";
    EXPECT_EQ(r.sigma_m, 0.0);
    if (e > 1e-9) {
      ++long_ones;
      excess.push_back(e);
    }
  }
  const double share = static_cast<double>(long_ones) / static_cast<double>(d.ranges.size());
  EXPECT_GT(d.ranges.size(), 600U);
  EXPECT_NEAR(share, 0.3, 0.06);        // binomial, n ~ 700: 0.06 is 3.5 sigma
  EXPECT_NEAR(mean(excess), 2.0, 0.5);  // exponential mean, n ~ 210: 0.5 is 3.6 sigma
}

TEST_F(SensorsV2, GnssHasNoFixInTheCoveredSectionOrTheOutage) {
  ASSERT_FALSE(dataset_.gnss.empty());
  std::vector<double> east, north, up;
  for (const auto& fix : dataset_.gnss) {
    const TruthState truth = trajectory_.at(fix.t);
    EXPECT_FALSE(truth.station_m >= 80.0 && truth.station_m < 120.0) << fix.t;
    EXPECT_FALSE(fix.t >= 1.0 && fix.t < 2.0) << fix.t;
    EXPECT_EQ(fix.sigma_h_m, 1.0);
    EXPECT_EQ(fix.sigma_v_m, 2.0);
    ASSERT_TRUE(fix.speed_mps.has_value());
    EXPECT_NEAR(*fix.speed_mps, 10.0, 0.25);  // 5 sigma
    ASSERT_TRUE(fix.course_rad.has_value());
    EXPECT_NEAR(*fix.course_rad, 0.0, 1e-12);  // straight east, no course noise asked
    const Eigen::Vector3d error = fix.position - truth.position_enu;
    east.push_back(error.x());
    north.push_back(error.y());
    up.push_back(error.z());
  }
  // 2 Hz over ~20 s; the covered section (stations 80-120 m) is t = 8-12 s at 10 m/s.
  const auto after = std::count_if(dataset_.gnss.begin(), dataset_.gnss.end(),
                                   [](const io::GnssRecord& fix) { return fix.t >= 12.0; });
  EXPECT_GT(after, 10);
  EXPECT_NEAR(rms(east), 1.0, 0.35);  // white, n ~ 30: loose but catches a unit slip
  EXPECT_NEAR(rms(up), 2.0, 0.7);
}

TEST_F(SensorsV2, CorrelatedGnssErrorKeepsItsSigma) {
  Scenario s = scenario_;
  s.sensors.gnss.covered.clear();
  s.sensors.gnss.outages.clear();
  s.sensors.gnss.rate_hz = 20;
  s.sensors.gnss.correlation_time_s = 2.0;
  const io::Dataset d = simulate(s, 11);
  std::vector<double> east;
  double lag1 = 0.0;
  for (std::size_t i = 0; i < d.gnss.size(); ++i) {
    east.push_back(d.gnss[i].position.x() - trajectory_.at(d.gnss[i].t).position_enu.x());
    if (i > 0) lag1 += east[i] * east[i - 1];
  }
  // Gauss-Markov: lag-1 correlation exp(-dt / tau) = exp(-0.025) ~ 0.975.
  const double correlation = lag1 / (static_cast<double>(east.size() - 1) * rms(east) * rms(east));
  EXPECT_GT(correlation, 0.9);
  EXPECT_NEAR(rms(east), 1.0, 0.6);  // only ~10 correlation times: a loose band
}

TEST_F(SensorsV2, OdometryReadsSpeedAndTheBiasedYawRate) {
  ASSERT_EQ(dataset_.odometry.size(), sample_times(20.0, trajectory_.duration_s()).size());
  std::vector<double> speed_error, yaw_rate;
  for (const auto& r : dataset_.odometry) {
    speed_error.push_back(r.speed_mps - trajectory_.at(r.t).speed_mps);
    yaw_rate.push_back(r.yaw_rate_rad_s);
  }
  EXPECT_NEAR(rms(speed_error), 0.01, 0.002);
  constexpr double kBias = 0.5 * 3.141592653589793 / 180.0;
  for (double w : yaw_rate) EXPECT_NEAR(w, kBias, 1e-12);  // straight road, no noise asked
}

TEST_F(SensorsV2, FilesValidateAsVersion2) {
  const fs::path dir = fs::temp_directory_path() / ("tagnav_sim_v2_" + std::to_string(::getpid()));
  io::write_dataset(dataset_, dir.string());
  io::Dataset read;
  const io::ValidationReport report = io::validate_dataset(dir.string(), &read);
  EXPECT_TRUE(report.ok()) << (report.errors.empty() ? "" : report.errors.front().to_string());
  EXPECT_EQ(read.meta.format_version, 2);
  EXPECT_EQ(read.ranges.size(), dataset_.ranges.size());
  EXPECT_EQ(read.gnss.size(), dataset_.gnss.size());
  EXPECT_EQ(read.odometry.size(), dataset_.odometry.size());
  fs::remove_all(dir);
}

TEST(SensorsV2Defaults, OffUnlessAskedSoPresetsAreUnchanged) {
  const SensorOptions defaults;
  EXPECT_FALSE(defaults.ranges.present);
  EXPECT_FALSE(defaults.gnss.present);
  EXPECT_FALSE(defaults.odometry.present);
  Scenario s = parse_scenario(
      "road: {shape: straight, length_m: 50}\nmotion: {initial_speed_mps: 10}\n", "plain.yaml");
  const io::Dataset d = simulate(s, 1);
  EXPECT_TRUE(d.ranges.empty());
  EXPECT_TRUE(d.gnss.empty());
  EXPECT_TRUE(d.odometry.empty());
  EXPECT_TRUE(d.meta.rfid.present);
}

TEST(SensorsV2Scenario, BadOptionsNameTheirKey) {
  const auto error_of = [](const std::string& sensors) {
    try {
      (void)parse_scenario(
          "road: {shape: straight, length_m: 50}\n"
          "motion: {initial_speed_mps: 10}\nsensors:\n" +
              sensors,
          "bad.yaml");
    } catch (const Error& e) {
      return e.issues().front().to_string();
    }
    return std::string("no error");
  };
  EXPECT_THAT(error_of("  ranges: {present: true, nlos_probability: 2}\n"),
              ::testing::HasSubstr("sensors.ranges.nlos_probability"));
  EXPECT_THAT(
      error_of("  gnss: {present: true, covered: [{start_station_m: 5, end_station_m: 1}]}\n"),
      ::testing::HasSubstr("end_station_m"));
  EXPECT_THAT(error_of("  odometry: {present: true, yaw_rate_noise_deg_s: -1}\n"),
              ::testing::HasSubstr("sensors.odometry.yaw_rate_noise_deg_s"));
  EXPECT_THAT(error_of("  gnss: {rate: 1}\n"), ::testing::HasSubstr("rate"));
}

TEST(SensorsV2Scenario, RangesNeedAnExistingAntenna) {
  Scenario s = parse_scenario(kScenario, "v2.yaml");
  s.sensors.ranges.antenna = 3;
  EXPECT_THROW((void)simulate(s, 1), Error);
}

}  // namespace
}  // namespace tagnav::sim

namespace tagnav::sim {
namespace {

// The committed test datasets (tests/data, docs/scenarios.md "Test datasets") are exactly what
// `tagnav simulate tests/data/<name>_scenario.yaml -o tests/data/<name>` writes.
TEST(SensorsV2TestData, CommittedDatasetsAreTheirScenariosOutput) {
  const char* source = std::getenv("TAGNAV_SOURCE_DIR");
  ASSERT_NE(source, nullptr) << "run through ctest (TAGNAV_SOURCE_DIR)";
  const fs::path root(source);
  for (const std::string name : {"uwb_robot", "gnss_outage"}) {
    // The provenance names the scenario as given on the command line: a relative path.
    const fs::path previous = fs::current_path();
    fs::current_path(root);
    const Scenario scenario = load_scenario("tests/data/" + name + "_scenario.yaml");
    fs::current_path(previous);
    const fs::path out =
        fs::temp_directory_path() / ("tagnav_sim_data_" + name + std::to_string(::getpid()));
    io::write_dataset(simulate(scenario, scenario.seed), out.string());
    std::size_t files = 0, bytes = 0;
    for (const auto& entry : fs::directory_iterator(out)) {
      const fs::path committed = root / "tests" / "data" / name / entry.path().filename();
      ASSERT_TRUE(fs::exists(committed)) << committed;
      std::ifstream a(entry.path(), std::ios::binary), b(committed, std::ios::binary);
      const std::string x((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
      const std::string y((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
      EXPECT_EQ(x, y) << committed << " differs from its scenario's output: regenerate it";
      ++files;
      bytes += y.size();
    }
    EXPECT_LT(bytes, 300U * 1024U) << name << ": test datasets stay small";
    EXPECT_GE(files, 5U) << name;
    fs::remove_all(out);
  }
}

}  // namespace
}  // namespace tagnav::sim
