#pragma once
// Internal to tagnav_report: series colours and markers, shared by the gnuplot SVGs and the
// plotly charts of report.html so that a series looks the same in both.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "tagnav/report/figure.hpp"

namespace tagnav::report::detail {

/// Colour of the index-th series of a figure (the "tab10" palette, distinguishable in print).
[[nodiscard]] constexpr std::string_view series_colour(std::size_t index) {
  constexpr std::array<std::string_view, 10> kPalette = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                                         "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                                         "#bcbd22", "#17becf"};
  return kPalette[index % kPalette.size()];
}

/// A marker shape: gnuplot point type and plotly symbol. Our series take filled shapes,
/// published series open ones, each cycling on its own so published markers stay distinct.
struct Marker {
  int gnuplot_point_type;
  std::string_view plotly_symbol;
};

[[nodiscard]] constexpr Marker series_marker(std::size_t index, bool published) {
  constexpr std::array<Marker, 5> kFilled = {Marker{7, "circle"}, Marker{5, "square"},
                                             Marker{9, "triangle-up"}, Marker{11, "triangle-down"},
                                             Marker{13, "diamond"}};
  constexpr std::array<Marker, 5> kOpen = {
      Marker{6, "circle-open"}, Marker{4, "square-open"}, Marker{8, "triangle-up-open"},
      Marker{10, "triangle-down-open"}, Marker{12, "diamond-open"}};
  return published ? kOpen[index % kOpen.size()] : kFilled[index % kFilled.size()];
}

/// Legend entry: the series name, with " (published)" added when a paper's value does not
/// already say so.
[[nodiscard]] inline std::string legend_name(const Series& series) {
  if (!series.published || series.name.find("published") != std::string::npos) return series.name;
  return series.name + " (published)";
}

}  // namespace tagnav::report::detail
