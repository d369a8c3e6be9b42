// The embedded scenario presets; the bytes come from the file CMake generates from
// scenarios/*.yaml (one .incbin each, see src/CMakeLists.txt).
#include "tagnav/repro/presets.hpp"

#include <algorithm>

#include "tagnav/core/error.hpp"

namespace tagnav::repro {
namespace detail {
const std::vector<std::pair<std::string_view, std::string_view>>& embedded_presets();
}  // namespace detail

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::embedded_presets()) names.emplace_back(name);
  std::sort(names.begin(), names.end());
  return names;
}

std::string_view preset_yaml(std::string_view name) {
  for (const auto& [preset, text] : detail::embedded_presets()) {
    if (preset == name) return text;
  }
  std::string known;
  for (const auto& preset : preset_names()) known += (known.empty() ? "" : ", ") + preset;
  throw Error("", 0, "preset",
              "unknown scenario preset '" + std::string(name) + "' (known: " + known + ")");
}

sim::Scenario preset_scenario(std::string_view name) {
  return sim::parse_scenario(std::string(preset_yaml(name)),
                             "scenarios/" + std::string(name) + ".yaml");
}

}  // namespace tagnav::repro
