// Writes a small ExperimentReport with write_experiment_outputs, for the headless-Chromium check
// of report.html (tests/cli/experiment_report.cmake, web/check_experiment_report.mjs) without a
// full `tagnav reproduce` run. Usage: tagnav_sample_experiment_report DIR
#include <exception>
#include <iostream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/report/figure.hpp"

namespace {

using tagnav::report::Series;

Series series(const char* name, std::vector<double> x, std::vector<double> y, bool published) {
  Series s;
  s.name = name;
  s.x = std::move(x);
  s.y = std::move(y);
  s.published = published;
  return s;
}

tagnav::report::ExperimentReport sample() {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  tagnav::report::ExperimentReport report;
  // Markup and a script end tag in every kind of text: the page must show them as text.
  report.title = "Sample reproduction </script> & <i>escaping</i>";
  report.summary = "Two tables, two figures; seeds 1-5.\nSecond line of the summary.";
  report.messages = {"A finding a reader must see: 48 % < 50 %."};

  tagnav::report::Table errors;
  errors.id = "sample_table1";
  errors.title = "Errors per method";
  errors.columns = {"method", "RMS [m]", "lane rate"};
  errors.rows = {{std::string("togashi"), 0.61, 0.98},
                 {std::string("fukf </script>"), 1.25, kNaN},
                 {std::string("S (published)"), 1.1, 0.95}};
  errors.caption = "Mean over 5 seeds.";
  tagnav::report::Table models;
  models.id = "sample_table2";
  models.title = "Ranging models";
  models.columns = {"model", "MAE [m]"};
  models.rows = {{std::string("path loss"), 2.3}, {std::string("LS-SVM"), 0.9}};
  report.tables = {errors, models};

  tagnav::report::Figure spacing;
  spacing.id = "sample_fig_spacing";
  spacing.title = "Error vs tag spacing";
  spacing.x_label = "tag spacing [m]";
  spacing.y_label = "RMS error [m]";
  spacing.log_x = true;
  spacing.log_y = true;
  Series ours = series("tagnav, 8 antennas", {0.5, 1, 2, 4}, {0.4, 0.7, kNaN, 2.9}, false);
  ours.y_low = {0.3, 0.6, kNaN, 2.5};
  ours.y_high = {0.5, 0.9, kNaN, 3.4};
  Series four = series("tagnav, 4 antennas", {0.5, 1, 2, 4}, {0.6, 1.0, 1.9, 3.8}, false);
  four.style = Series::Style::kLines;
  Series paper = series("T Fig. 6", {0.5, 1, 2, 4}, {0.45, 0.8, 1.6, 3.1}, true);
  spacing.series = {ours, four, paper};
  spacing.caption = "Dashed: the paper's values. Bars: min-max over seeds.";
  tagnav::report::Figure count;
  count.id = "sample_fig_count";
  count.title = "Received signals per epoch";
  count.x_label = "t [s]";
  count.y_label = "signals";
  Series received = series("received", {0, 1, 2, 3}, {10, 22, 33, 31}, false);
  received.style = Series::Style::kPoints;
  count.series = {received};
  report.figures = {spacing, count};
  return report;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: tagnav_sample_experiment_report DIR\n";
    return 2;
  }
  try {
    const auto outputs = tagnav::report::write_experiment_outputs(sample(), argv[1]);
    for (const auto& message : outputs.messages) std::cerr << message << '\n';
    std::cout << "wrote " << outputs.files.size() << " files into " << argv[1]
              << (outputs.svg_written ? " (with SVG)" : " (no SVG)") << '\n';
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << '\n';
    return 1;
  }
  return 0;
}
