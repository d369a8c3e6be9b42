// Regression pin for the performance work on the filters (docs/performance.md "## Filters"):
// GIVEN the shared synthetic test drive (song_test_drive.hpp) and a Song method with fixed
// options, WHEN it runs, THEN its final estimate equals the one the code produced at commit
// 40f02c3 (before the per-step allocation / trigonometry / Cholesky work) to round-off.
// A faster filter must compute the same numbers: other work calibrates on these outputs.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <string>

#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

// Reordered floating-point evaluation (fused trigonometry, sparse products, cached factors)
// changes results at the 1e-13 m level over a 40 s drive; 1e-9 m is issue 6's round-off bar.
constexpr double kRoundOffM = 1e-9;

struct Pin {
  const char* method;
  const char* config;
  int drive;  // 0: default drive, 1: 1 m range noise, tags at their own phase, seed 5
  std::array<double, 5> final_state;  // pe, pn [m], ve, vn [m/s], yaw [rad] at t = 40 s
};

// Values printed with %.17g from the code at commit 40f02c3.
const Pin kPins[] = {
    {"fusion-ekf",
     "{}",
     0,
     {373.49636993310781, 142.05701137136339, 11.471152089678462, 3.5319652990759778,
      0.30145603344241567}},
    {"fukf",
     "{shared_scale_ranges: false}",
     0,
     {373.49429761456156, 142.05670347600935, 11.481419791379672, 3.5343383242326274,
      0.30145894168876419}},
    {"rfid-ekf", "{}", 0, {369.3030219491514, 140.57383395640124, 0.0, 0.0, 0.0}},
    {"dr",
     "{}",
     0,
     {378.96271968813085, 129.32211662016948, 11.577213709647191, 3.190972551277159,
      0.30152961797223893}},
    {"fusion-ekf",
     "{sequential_updates: true}",
     1,
     {373.26323742489961, 142.01160348980864, 11.439351530067345, 3.56746561338191,
      0.29913879440602287}},
    {"fukf",
     "{sequential_updates: true, shared_scale_ranges: false}",
     1,
     {373.28149188175053, 141.24360658968737, 11.49848558033788, 3.3852276080703931,
      0.29913337570184273}},
    // fukf's default since session 11 (shared_scale_ranges: true), printed with %.17g from the
    // code of that commit.
    {"fukf",
     "{}",
     0,
     {373.49593582895739, 142.05712943487512, 11.481413576398126, 3.5343666881801514,
      0.3014589641213965}},
    {"fukf",
     "{sequential_updates: true}",
     1,
     {373.27513474521379, 142.01030330963212, 11.442886492545115, 3.5655210068505321,
      0.29913797122000257}},
};

TEST(SongRegression, FinalStatesEqualThePinnedOnesToRoundOff) {
  testing::DriveOptions options[2];
  options[0].duration_s = 40.0;
  options[1].duration_s = 40.0;
  options[1].range_sigma_m = 1.0;
  options[1].seed = 5;
  options[1].rfid_phase_spread = true;
  const testing::Drive drives[2] = {testing::make_drive(options[0]),
                                    testing::make_drive(options[1])};
  for (const Pin& pin : kPins) {
    const testing::Drive& drive = drives[pin.drive];
    auto estimator = make_estimator(pin.method, drive.context(), YAML::Load(pin.config));
    const testing::RunOutput output = testing::run(*estimator, drive.events);
    const std::string label = std::string(pin.method) + " " + pin.config;
    ASSERT_FALSE(output.estimates.empty()) << label;
    const Estimate& last = output.estimates.back();
    EXPECT_DOUBLE_EQ(last.t, 40.0) << label;
    EXPECT_NEAR(last.position.x(), pin.final_state[0], kRoundOffM) << label;
    EXPECT_NEAR(last.position.y(), pin.final_state[1], kRoundOffM) << label;
    EXPECT_NEAR(last.velocity.x(), pin.final_state[2], kRoundOffM) << label;
    EXPECT_NEAR(last.velocity.y(), pin.final_state[3], kRoundOffM) << label;
    EXPECT_NEAR(last.yaw, pin.final_state[4], kRoundOffM) << label;
  }
}

}  // namespace
}  // namespace tagnav::estimators
