// Embeds scenarios/default.yaml into the binary (GNU assembler .incbin; C++20 has no #embed).
#include "default_scenario.hpp"

#include <cstddef>

__asm__(
    ".section .rodata\n"
    ".global tagnav_default_scenario_begin\n"
    "tagnav_default_scenario_begin:\n"
    ".incbin \"" TAGNAV_DEFAULT_SCENARIO_PATH
    "\"\n"
    ".global tagnav_default_scenario_end\n"
    "tagnav_default_scenario_end:\n"
    ".byte 0\n"
    ".previous\n");

extern "C" const char tagnav_default_scenario_begin[];
extern "C" const char tagnav_default_scenario_end[];

namespace tagnav::cli {

std::string_view default_scenario_yaml() {
  return {tagnav_default_scenario_begin,
          static_cast<std::size_t>(tagnav_default_scenario_end - tagnav_default_scenario_begin)};
}

}  // namespace tagnav::cli
