#include "tagnav/estimators/dr.hpp"

#include <yaml-cpp/yaml.h>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators {

FusionEkfOptions dr_options_from_yaml(const YAML::Node& node) {
  if (node && node.IsMap() && node["use_ranges"]) {
    const auto mark = node["use_ranges"].Mark();
    throw Error("", mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0, "use_ranges",
                "unknown option for dr (dead reckoning never uses ranges; use fusion-ekf)");
  }
  FusionEkfOptions options = FusionEkfOptions::from_yaml(node);
  options.sensors.use_ranges = false;
  return options;
}

std::unique_ptr<Estimator> make_dr_estimator(const EstimatorContext& context,
                                             const YAML::Node& config) {
  return std::make_unique<FusionEkfEstimator>(context, dr_options_from_yaml(config), "dr");
}

}  // namespace tagnav::estimators
