// libFuzzer target: the method configuration readers (`tagnav locate -c CONFIG.yaml`): every
// registered method's options from YAML text, on the context of tests/data/valid_small. The
// first byte picks the method (mod the number of methods), the rest is the YAML.
// Invariant: a configured estimator or a tagnav::Error naming the key (no yaml-cpp exception,
// no other exception, no crash), as `tagnav locate` promises.
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace {

struct Site {
  tagnav::io::Dataset dataset =
      tagnav::io::read_dataset(std::string(TAGNAV_SOURCE_DIR) + "/tests/data/valid_small");
  tagnav::estimators::DatasetContext context{dataset, nullptr};
  std::vector<std::string> methods = tagnav::estimators::method_names();
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Site site;
  if (size == 0) return 0;
  const std::string& method = site.methods[data[0] % site.methods.size()];
  YAML::Node config;
  try {
    // Loading the text is yaml-cpp's own parser; `tagnav locate` turns its exceptions into
    // tagnav::Error with the line (cmd_locate.cpp load_config). The readers start here.
    config = YAML::Load(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  } catch (const YAML::Exception&) {
    return 0;
  }
  if (!config.IsNull() && !config.IsMap()) return 0;  // load_config refuses a non-map
  if (config.IsNull()) config = YAML::Node(YAML::NodeType::Map);
  try {
    (void)tagnav::estimators::make_estimator(method, site.context.context(), config);
  } catch (const tagnav::Error&) {
  }
  return 0;
}
