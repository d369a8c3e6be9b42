#include "tagnav/estimators/registry.hpp"

#include <yaml-cpp/yaml.h>

#include <functional>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/dr.hpp"
#include "tagnav/estimators/fukf.hpp"
#include "tagnav/estimators/fusion_ekf.hpp"
#include "tagnav/estimators/multilateration.hpp"
#include "tagnav/estimators/rfid_ekf.hpp"
#include "tagnav/estimators/tight.hpp"
#include "tagnav/estimators/togashi.hpp"

namespace tagnav::estimators {
namespace {

using Factory =
    std::function<std::unique_ptr<Estimator>(const EstimatorContext&, const YAML::Node&)>;

// One line per method; the order is the order users see in --help and reports.
const std::vector<std::pair<std::string, Factory>>& factories() {
  static const std::vector<std::pair<std::string, Factory>> table = {
      {"togashi", make_togashi_estimator},   {"multilateration", make_multilateration_estimator},
      {"rfid-ekf", make_rfid_ekf_estimator}, {"fusion-ekf", make_fusion_ekf_estimator},
      {"fukf", make_fukf_estimator},         {"dr", make_dr_estimator},
      {"ukf", make_fusion_ukf_estimator},    {"tight", make_tight_estimator},
  };
  return table;
}

}  // namespace

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const auto& [name, factory] : factories()) names.push_back(name);
  return names;
}

std::unique_ptr<Estimator> make_estimator(const std::string& name, const EstimatorContext& context,
                                          const YAML::Node& config) {
  for (const auto& [known, factory] : factories()) {
    if (known == name) return factory(context, config);
  }
  std::string known_list;
  for (const auto& [known, factory] : factories())
    known_list += (known_list.empty() ? "" : ", ") + known;
  throw Error(
      "", 0, "--method",
      "unknown method '" + name + "' (known: " + (known_list.empty() ? "none" : known_list) + ")");
}

}  // namespace tagnav::estimators
