// rfid-ekf during a 10 s RFID outage (issue 15 "Why" 4): the random walk alone reported
// σ ≈ 16 m while the car drove 80+ m away; the reported 95 % ellipse must hold the truth.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <vector>

#include "song_test_drive.hpp"
#include "tagnav/estimators/registry.hpp"

namespace tagnav::estimators {
namespace {

using testing::DriveOptions;
using testing::make_drive;

constexpr double kNees95 = 5.991464547107979;  // χ²₂ 95 % quantile, −2 ln 0.05

struct OutageRun {
  int outage_epochs = 0;              // epochs in [11, 18) s
  int outside = 0;                    // of them, truth outside the reported 95 % ellipse
  std::vector<double> before, after;  // errors in [3, 8) s and [21, 30] s [m]
};

OutageRun run_outage(const YAML::Node& config) {
  // The synthetic tunnel drive at 8-10 m/s with no RFID in [8, 18) s.
  DriveOptions options;
  options.duration_s = 30.0;
  options.rfid_outage_begin_s = 8.0;
  options.rfid_outage_end_s = 18.0;
  const auto drive = make_drive(options);
  auto estimator = make_estimator("rfid-ekf", drive.context(), config);
  std::vector<Estimate> estimates;
  for (const auto& event : drive.events) estimator->process(event, estimates);
  estimator->finish(estimates);
  OutageRun run;
  for (const Estimate& e : estimates) {
    EXPECT_TRUE(e.position.allFinite() && e.covariance.allFinite());
    const Eigen::Vector2d error = e.position.head<2>() - drive.at(e.t).p;
    if (e.t >= 11.0 && e.t < 18.0) {
      ++run.outage_epochs;
      EXPECT_EQ(e.signals_used, 0) << e.t;
      if (error.dot(e.covariance.llt().solve(error)) > kNees95) ++run.outside;
    }
    if (e.t >= 3.0 && e.t < 8.0) run.before.push_back(error.norm());
    if (e.t >= 21.0) run.after.push_back(error.norm());
  }
  return run;
}

double rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v * v;
  return values.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(values.size()));
}

TEST(RfidEkfOutage, CovarianceHoldsTheTruthDuringAnRfidOutage) {
  // WHEN rfid-ekf runs with its defaults THEN from outage_after_s (3 s) into the outage to its
  // end every epoch's truth lies inside the reported 95 % ellipse, and after the outage the
  // filter is back at its accuracy from before (the criterion of SongMethods' outage test).
  const OutageRun run = run_outage(YAML::Node());
  EXPECT_GE(run.outage_epochs, 6);
  EXPECT_EQ(run.outside, 0);
  EXPECT_LT(rms(run.after), std::max(1.0, 2.0 * rms(run.before)));
}

TEST(RfidEkfOutage, TheRandomWalkAloneIsOverconfident) {
  // The behaviour before issue 15: without the outage term (pushed beyond the drive) the
  // random walk's σ = √(q t) falls behind the car and most outage epochs miss the ellipse.
  YAML::Node config;
  config["outage_after_s"] = 1e6;
  const OutageRun run = run_outage(config);
  EXPECT_GT(run.outside, run.outage_epochs / 2);
}

}  // namespace
}  // namespace tagnav::estimators
