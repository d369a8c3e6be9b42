// Embeds plotly.min.js into the library at build time (GNU assembler .incbin), so that
// reports are self-contained and nothing is read or fetched at run time. C++20 has no
// #embed; .incbin is the standard GNU-toolchain way and costs no build-time code generation.
#include "embedded_assets.hpp"

__asm__(
    ".section .rodata\n"
    ".balign 16\n"
    ".global tagnav_plotly_js_begin\n"
    "tagnav_plotly_js_begin:\n"
    ".incbin \"" TAGNAV_PLOTLY_JS_PATH
    "\"\n"
    ".global tagnav_plotly_js_end\n"
    "tagnav_plotly_js_end:\n"
    ".byte 0\n"
    ".previous\n");

extern "C" const char tagnav_plotly_js_begin[];
extern "C" const char tagnav_plotly_js_end[];

namespace tagnav::report::detail {

std::string_view plotly_js() {
  return {tagnav_plotly_js_begin,
          static_cast<std::size_t>(tagnav_plotly_js_end - tagnav_plotly_js_begin)};
}

}  // namespace tagnav::report::detail
