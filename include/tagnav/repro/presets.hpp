#pragma once
/// \file
/// The scenario presets of scenarios/*.yaml, embedded in the library at build time so that
/// `tagnav reproduce` runs exactly the files users can read, simulate and edit, without
/// looking for the source tree at run time.

#include <string>
#include <string_view>
#include <vector>

#include "tagnav/sim/scenario.hpp"

namespace tagnav::repro {

/// Names of the embedded presets (file stems, sorted), e.g. "togashi_back_0p5".
[[nodiscard]] std::vector<std::string> preset_names();
/// The YAML text of a preset; throws tagnav::Error listing the known names otherwise.
[[nodiscard]] std::string_view preset_yaml(std::string_view name);
/// The parsed preset (source name "scenarios/NAME.yaml").
[[nodiscard]] sim::Scenario preset_scenario(std::string_view name);

}  // namespace tagnav::repro
