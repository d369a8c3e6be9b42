#pragma once
/// \file
/// Estimator selection by name (the CLI's --method).

#include <memory>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// Names of all methods this build provides, in a stable order.
[[nodiscard]] std::vector<std::string> method_names();

/// Creates the method `name`, configured from `config` (a YAML map; null/empty = defaults).
/// Throws tagnav::Error for an unknown name or an invalid configuration (naming the key).
[[nodiscard]] std::unique_ptr<Estimator> make_estimator(const std::string& name,
                                                        const EstimatorContext& context,
                                                        const YAML::Node& config);

}  // namespace tagnav::estimators
