#pragma once
/// \file
/// `dr` (S §6.3.2): dead reckoning with the in-vehicle sensors only — the motion model of
/// S eq. (16) driven by the IMU [ax, ay, ωz], with the wheel speed and the compass heading
/// as measurements (the Fusion-EKF machinery with RFID ranges switched off). RFID is used
/// for nothing but the starting point when `initial.position` is not configured (a fix from
/// the first ranges, as a car entering a tunnel would have from GPS). docs/methods/dr.md.

#include <memory>

#include "tagnav/estimators/fusion_ekf.hpp"

namespace tagnav::estimators {

/// Options of `dr`: those of fusion-ekf without `use_ranges` (always false).
[[nodiscard]] FusionEkfOptions dr_options_from_yaml(const YAML::Node& node);

/// Registry factory.
[[nodiscard]] std::unique_ptr<Estimator> make_dr_estimator(const EstimatorContext& context,
                                                           const YAML::Node& config);

}  // namespace tagnav::estimators
