#pragma once
#include <string_view>

namespace tagnav::report::detail {
/// The minified plotly.js bundle (plotly.js-dist-min, see web/package.json).
std::string_view plotly_js();
}  // namespace tagnav::report::detail
