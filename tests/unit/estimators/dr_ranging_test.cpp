// dr on a dataset whose RSSI is not in dBm (issue 15 "Why" 6): dr ranges only for its first
// fix, so a configured initial position is enough; without one the refusal says so.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "song_test_drive.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"

namespace tagnav::estimators {
namespace {

TEST(DrRanging, NonDbmDatasetNeedsRangesOnlyForTheStart) {
  testing::Drive drive = testing::make_drive(testing::DriveOptions{});
  drive.meta.rssi_unit = io::RssiUnit::kNormalised255;
  EXPECT_THAT([&] { (void)make_estimator("dr", drive.context(), YAML::Node()); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr("initial: {position")));
  YAML::Node config;
  config["initial"]["position"].push_back(0.0);
  config["initial"]["position"].push_back(0.0);
  EXPECT_NO_THROW((void)make_estimator("dr", drive.context(), config));
  // fusion-ekf uses ranges throughout: no initial-position hint for it.
  try {
    (void)make_estimator("fusion-ekf", drive.context(), YAML::Node());
    ADD_FAILURE() << "fusion-ekf accepted a non-dBm dataset without ranging";
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), ::testing::Not(::testing::HasSubstr("initial: {position")));
  }
}

TEST(DrRanging, WithoutTagsNoRssiLawIsNeeded) {
  // A drive with GNSS / IMU only (no tag map) in a dataset whose RSSI unit is 0-255: no
  // reading can be converted, so no method may ask for a ranging law.
  testing::Drive drive = testing::make_drive(testing::DriveOptions{});
  drive.meta.rssi_unit = io::RssiUnit::kNormalised255;
  drive.tags = site::TagDatabase();
  for (const char* method : {"fusion-ekf", "ukf", "fukf", "dr", "rfid-ekf"}) {
    EXPECT_NO_THROW((void)make_estimator(method, drive.context(), YAML::Node())) << method;
  }
}

}  // namespace
}  // namespace tagnav::estimators
