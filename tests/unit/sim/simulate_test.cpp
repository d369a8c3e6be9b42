// End to end: every preset scenario simulates to a dataset that io::validate_dataset
// accepts; the same seed gives byte-identical files; a different seed does not.
#include "tagnav/sim/simulate.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tagnav/io/dataset_io.hpp"
#include "tagnav/sim/calibration.hpp"

namespace tagnav::sim {
namespace {

namespace fs = std::filesystem;

fs::path source_dir() {
  const char* dir = std::getenv("TAGNAV_SOURCE_DIR");
  // Test discovery runs without the CTest environment: fall back to the source tree the
  // build was configured from (tests/CMakeLists.txt).
  return dir != nullptr ? fs::path(dir) : fs::path(TAGNAV_TEST_SOURCE_DIR);
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("tagnav_sim_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(Simulate, SameSeedGivesByteIdenticalDataset) {
  Scenario scenario = load_scenario((source_dir() / "scenarios" / "default.yaml").string());
  scenario.motion.duration_s = 20.0;  // quick; the full drive is covered by the preset test
  const fs::path a = temp_dir("a"), b = temp_dir("b"), c = temp_dir("c");
  io::write_dataset(simulate(scenario, 17), a.string());
  io::write_dataset(simulate(scenario, 17), b.string());
  io::write_dataset(simulate(scenario, 18), c.string());
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(a)) {
    const auto name = entry.path().filename();
    EXPECT_EQ(slurp(entry.path()), slurp(b / name)) << name;
    ++files;
  }
  EXPECT_GE(files, 7U);  // dataset.yaml, tags, rfid, imu, wheel, compass, groundtruth
  EXPECT_NE(slurp(a / "rfid.csv"), slurp(c / "rfid.csv"));
  EXPECT_NE(slurp(a / "imu.csv"), slurp(c / "imu.csv"));
  // Separate streams: the ground truth does not depend on the noise seed.
  EXPECT_EQ(slurp(a / "groundtruth.csv"), slurp(c / "groundtruth.csv"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Simulate, DefaultScenarioHasLanesAndALaneChange) {
  const Scenario scenario = load_scenario((source_dir() / "scenarios" / "default.yaml").string());
  SimulationSummary summary;
  const io::Dataset d = simulate(scenario, 1, {}, &summary);
  EXPECT_GT(summary.duration_s, 60.0);
  EXPECT_LT(summary.duration_s, 120.0);
  bool lane0 = false, lane1 = false;
  for (const auto& g : d.groundtruth) {
    lane0 |= g.lane == 0;
    lane1 |= g.lane == 1;
    EXPECT_GE(g.lane, 0);
  }
  EXPECT_TRUE(lane0 && lane1);
  EXPECT_GT(d.rfid.size(), 1000U);
  EXPECT_EQ(d.meta.antennas.size(), 8U);
}

class PresetTest : public ::testing::TestWithParam<std::string> {};

TEST_P(PresetTest, OutputPassesValidation) {
  const fs::path file = source_dir() / "scenarios" / GetParam();
  Scenario scenario = load_scenario(file.string());
  // Keep the unit test quick: long presets are cut to their first 40 s.
  if (scenario.motion.duration_s == 0.0 || scenario.motion.duration_s > 40.0)
    scenario.motion.duration_s = 40.0;
  const fs::path out = temp_dir("preset");
  io::write_dataset(simulate(scenario, scenario.seed), out.string());
  const io::ValidationReport report = io::validate_dataset(out.string());
  for (const auto& issue : report.errors) ADD_FAILURE() << GetParam() << ": " << issue.to_string();
  EXPECT_TRUE(report.ok());
  fs::remove_all(out);
}

std::vector<std::string> presets() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(source_dir() / "scenarios")) {
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Scenarios, PresetTest, ::testing::ValuesIn(presets()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param.substr(0, info.param.size() - 5);
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

TEST(Calibration, FollowsSongProtocol) {
  const auto distances = calibration_distances();
  ASSERT_EQ(distances.size(), 45U);
  EXPECT_NEAR(distances.front(), 0.1, 1e-12);
  EXPECT_NEAR(distances[14], 1.5, 1e-12);
  EXPECT_NEAR(distances[15], 1.75, 1e-12);
  EXPECT_NEAR(distances.back(), 9.0, 1e-12);
  CalibrationOptions options;
  options.site = CalibrationSite::kOutdoor;
  const CalibrationData data = generate_calibration_samples(options);
  // 45 locations x 4 tags x 300 readings, all within 9 m of a -50 dBm r(1) tag: all received.
  EXPECT_EQ(data.raw.size(), 45U * 4U * 300U);
  EXPECT_EQ(data.means.size(), 45U * 4U);
  for (const auto& s : data.raw) {
    EXPECT_GE(s.rssi, 0.0);
    EXPECT_LE(s.rssi, 255.0);
    EXPECT_EQ(s.rssi, std::round(s.rssi));
  }
  // Stronger when closer, on average.
  EXPECT_GT(data.means.front().rssi, data.means.back().rssi + 50.0);
}

// S Table 1's STD columns from the generated means (0-255 units): the scatter of the four
// tags about each location's mean (the floor of any learned RSS->distance map; S: LS-SVM)
// and the residual of a log-distance fit (S: propagation model). Tolerance 25 %: the
// figures come from 180 means, and the channels are fitted to the paper, not derived.
TEST(Calibration, ReproducesSongTable1Spread) {
  struct Row {
    CalibrationSite site;
    double lssvm_std, model_std;  // S Table 1
  };
  for (const Row& row :
       {Row{CalibrationSite::kLaboratory, 4.07, 8.19}, Row{CalibrationSite::kOutdoor, 3.13, 8.28},
        Row{CalibrationSite::kTunnel, 5.52, 10.43}}) {
    CalibrationOptions options;
    options.site = row.site;
    const CalibrationData data = generate_calibration_samples(options);
    ASSERT_EQ(data.means.size() % 4, 0U);
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const auto n = static_cast<double>(data.means.size());
    for (const auto& m : data.means) {
      const double x = std::log10(m.distance_m);
      sx += x;
      sy += m.rssi;
      sxx += x * x;
      sxy += x * m.rssi;
    }
    const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx), a = (sy - b * sx) / n;
    double fit2 = 0, scatter2 = 0;
    for (std::size_t i = 0; i < data.means.size(); i += 4) {
      double mean = 0;
      for (std::size_t k = 0; k < 4; ++k) mean += data.means[i + k].rssi / 4.0;
      for (std::size_t k = 0; k < 4; ++k) {
        const auto& m = data.means[i + k];
        const double e = m.rssi - a - b * std::log10(m.distance_m);
        fit2 += e * e;
        scatter2 += (m.rssi - mean) * (m.rssi - mean);
      }
    }
    const double fit_std = std::sqrt(fit2 / n);
    const double scatter_std = std::sqrt(scatter2 / (n * 3.0 / 4.0));  // 3 dof per location
    EXPECT_NEAR(scatter_std, row.lssvm_std, 0.25 * row.lssvm_std) << static_cast<int>(row.site);
    EXPECT_NEAR(fit_std, row.model_std, 0.25 * row.model_std) << static_cast<int>(row.site);
  }
}

}  // namespace
}  // namespace tagnav::sim
