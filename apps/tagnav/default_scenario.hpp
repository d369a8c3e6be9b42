#pragma once
#include <string_view>

namespace tagnav::cli {
/// scenarios/default.yaml as it was at build time (embedded, so `tagnav demo` needs no files).
std::string_view default_scenario_yaml();
}  // namespace tagnav::cli
