// Fault catalogue (issue 15, docs/reliability.md): the Song methods on the synthetic tunnel
// drive with 30 % dead tags and with 5 % of the readings +20 dB outliers. Each must emit only
// finite estimates and stay within a stated factor of its clean-run RMS.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include "song_test_drive.hpp"
#include "tagnav/estimators/registry.hpp"

namespace tagnav::estimators {
namespace {

using testing::Drive;
using testing::DriveOptions;
using testing::make_drive;

// Factor over the clean RMS (floored at kRmsFloor_m) a fault may cost. Measured on this
// drive (the *_ratio test properties): dead tags 0.36-1.76x (rfid-ekf the highest), outliers
// 0.85-1.74x (multilateration); 2.5x leaves room over the highest while a method that
// followed the outliers (ranges 10x too short) would land far above it.
constexpr double kFaultFactor = 2.5;
constexpr double kRmsFloor_m = 0.5;  // below this a ratio of two small numbers says nothing

double rms_error(const Drive& drive, const std::vector<io::Event>& events,
                 const std::string& method) {
  auto estimator = make_estimator(method, drive.context(), YAML::Node());
  std::vector<Estimate> estimates;
  for (const auto& event : events) estimator->process(event, estimates);
  estimator->finish(estimates);
  double sum = 0.0;
  int n = 0;
  for (const Estimate& e : estimates) {
    EXPECT_TRUE(e.position.allFinite() && e.covariance.allFinite()) << method << " t " << e.t;
    if (e.t < 3.0) continue;  // initialisation
    sum += (e.position.head<2>() - drive.at(e.t).p).squaredNorm();
    ++n;
  }
  EXPECT_GT(n, 10) << method;
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

const char* const kMethods[] = {"multilateration", "rfid-ekf", "fusion-ekf", "fukf", "dr"};

TEST(FaultCatalogue, ThirtyPercentDeadTags) {
  DriveOptions options;
  options.duration_s = 30.0;
  const Drive drive = make_drive(options);
  // Each tag is dead with probability 0.3 (fixed seed): silent for the whole drive.
  std::mt19937_64 rng(30);
  std::unordered_set<io::TagId> dead;
  for (const auto& tag : drive.tags.tags()) {
    if (std::uniform_real_distribution<double>(0.0, 1.0)(rng) < 0.3) dead.insert(tag.id);
  }
  std::vector<io::Event> faulty;
  for (const auto& event : drive.events) {
    const auto* rfid = std::get_if<io::RfidRecord>(&event);
    if (rfid != nullptr && dead.count(rfid->tag_id) > 0) continue;
    faulty.push_back(event);
  }
  for (const char* method : kMethods) {
    const double clean = rms_error(drive, drive.events, method);
    const double with_fault = rms_error(drive, faulty, method);
    EXPECT_LT(with_fault, kFaultFactor * std::max(clean, kRmsFloor_m))
        << method << ": clean " << clean << " m, 30 % dead tags " << with_fault << " m";
    ::testing::Test::RecordProperty(std::string(method) + "_ratio",
                                    std::to_string(with_fault / std::max(clean, kRmsFloor_m)));
  }
}

TEST(FaultCatalogue, FivePercentPlusTwentyDbOutliers) {
  DriveOptions options;
  options.duration_s = 30.0;
  const Drive drive = make_drive(options);
  std::mt19937_64 rng(5);
  std::vector<io::Event> faulty = drive.events;
  for (auto& event : faulty) {
    auto* rfid = std::get_if<io::RfidRecord>(&event);
    if (rfid != nullptr && std::uniform_real_distribution<double>(0.0, 1.0)(rng) < 0.05) {
      rfid->rssi += 20.0;  // a reflection or a near tag: the range reads 10x too short
    }
  }
  for (const char* method : kMethods) {
    const double clean = rms_error(drive, drive.events, method);
    const double with_fault = rms_error(drive, faulty, method);
    EXPECT_LT(with_fault, kFaultFactor * std::max(clean, kRmsFloor_m))
        << method << ": clean " << clean << " m, 5 % +20 dB outliers " << with_fault << " m";
    ::testing::Test::RecordProperty(std::string(method) + "_ratio",
                                    std::to_string(with_fault / std::max(clean, kRmsFloor_m)));
  }
}

}  // namespace
}  // namespace tagnav::estimators
