// libFuzzer target: the scenario YAML reader (`tagnav simulate SCENARIO.yaml`).
// Invariant: a scenario or a tagnav::Error (yaml-cpp's own exceptions must not escape).
#include <cstddef>
#include <cstdint>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)tagnav::sim::parse_scenario(std::string(reinterpret_cast<const char*>(data), size),
                                      "fuzz.yaml");
  } catch (const tagnav::Error&) {
  }
  return 0;
}
