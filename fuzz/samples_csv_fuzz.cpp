// libFuzzer target: the calibration sample reader (`tagnav calibrate SAMPLES.csv`).
// Invariant: either a validated sample set (finite, 0 < distance <= kMaxSampleDistance_m)
// or a tagnav::Error; nothing else escapes.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const tagnav::ranging::SampleSet set = tagnav::ranging::read_samples_csv(in, "fuzz.csv");
    for (const auto& sample : set.samples) {
      if (!std::isfinite(sample.rssi) || !(sample.distance > 0.0) ||
          sample.distance > tagnav::ranging::kMaxSampleDistance_m) {
        std::abort();  // validate_samples let an unusable sample through
      }
    }
  } catch (const tagnav::Error&) {
  }
  return 0;
}
