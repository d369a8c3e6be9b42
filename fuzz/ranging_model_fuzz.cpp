// libFuzzer target: the ranging-model reader (`--ranging MODEL.txt`, RangingModel::save).
// Invariant: a tagnav::Error or a model; a loaded model answers distance() without crashing.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/ranging/ranging_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto model = tagnav::ranging::load_ranging_model(in, "fuzz-model.txt");
    for (const double rssi : {-120.0, -70.0, -20.0, 0.0, 100.0, 255.0}) {
      (void)model->distance(rssi);
      (void)model->in_calibrated_range(rssi);
    }
  } catch (const tagnav::Error&) {
  }
  return 0;
}
