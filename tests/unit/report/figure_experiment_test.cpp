#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "unit/report/figure_samples.hpp"

namespace tagnav::report {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing_samples::fresh_dir;
using testing_samples::make_series;
using testing_samples::read_text;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ExperimentReport sample_report() {
  ExperimentReport report;
  report.title = "Togashi </script> & <b>reproduction</b>";
  report.summary = "Seeds 1-3 on the *backstreet* preset.";
  report.messages = {"T eq. (2) sign & direction: see docs."};
  Table table;
  table.id = "togashi_table6";
  table.title = "T Table VI: antennas";
  table.columns = {"antennas", "RMS [m]"};
  table.rows = {{std::string("8"), 0.61}, {std::string("4 <b>"), kNaN}};
  table.caption = "Mean over seeds.";
  Table second = table;
  second.id = "togashi_table7";
  second.title = "T Table VII";
  report.tables = {table, second};

  Figure spacing;
  spacing.id = "togashi_fig6";
  spacing.title = "T Fig. 6: error vs spacing";
  spacing.x_label = "tag spacing [m]";
  spacing.y_label = "RMS error [m]";
  spacing.log_y = true;
  Series ours =
      make_series("tagnav", {0.5, 1, 2}, {0.5, kNaN, 2}, {0.4, kNaN, 1.5}, {0.7, kNaN, 2.5});
  Series paper = make_series("T Fig. 6", {0.5, 1, 2}, {0.45, 0.9, 1.8});
  paper.published = true;
  spacing.series = {ours, paper};
  spacing.caption = "Dashed: published.";
  Figure count;
  count.id = "togashi_fig8";
  count.title = "T Fig. 8 [signals]";
  count.series = {make_series("received", {1, 2, 3}, {10, 20, 33})};
  report.figures = {spacing, count};
  return report;
}

std::set<std::string> relative_files(const ExperimentOutputs& outputs, const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& file : outputs.files) files.insert(fs::relative(file, dir).generic_string());
  return files;
}

// The figure JSON handed to plotly, parsed back from the page.
nlohmann::json page_figures(const std::string& html) {
  const std::string start = "const tagnavFigures = ";
  const auto begin = html.find(start);
  const auto end = html.find(";\nfor (const [id, fig]", begin);
  if (begin == std::string::npos || end == std::string::npos) return nullptr;
  return nlohmann::json::parse(html.substr(begin + start.size(), end - begin - start.size()));
}

TEST(ExperimentOutputs, WritesEveryExpectedFile) {
  const fs::path dir = fresh_dir("outputs") / "togashi";  // created by the writer
  const ExperimentOutputs outputs = write_experiment_outputs(sample_report(), dir);
  std::set<std::string> expected = {"README.md",
                                    "report.html",
                                    "tables/togashi_table6.md",
                                    "tables/togashi_table6.csv",
                                    "tables/togashi_table7.md",
                                    "tables/togashi_table7.csv",
                                    "figures/togashi_fig6.csv",
                                    "figures/togashi_fig8.csv"};
  EXPECT_EQ(outputs.svg_written, svg_figures_available());
  if (outputs.svg_written) {
    expected.insert("figures/togashi_fig6.svg");
    expected.insert("figures/togashi_fig8.svg");
    EXPECT_TRUE(outputs.messages.empty());
  }
  EXPECT_EQ(relative_files(outputs, dir), expected);
  for (const auto& file : outputs.files) EXPECT_GT(fs::file_size(file), 0U) << file;

  const std::string readme = read_text(dir / "README.md");
  EXPECT_THAT(readme, HasSubstr("# Togashi </script> & <b>reproduction</b>\n"));
  EXPECT_THAT(readme, HasSubstr("Seeds 1-3 on the *backstreet* preset."));
  EXPECT_THAT(readme, HasSubstr("- T eq. (2) sign & direction: see docs."));
  EXPECT_THAT(readme, HasSubstr("### T Table VI: antennas\n\n| antennas | RMS [m] |"));
  EXPECT_THAT(readme, HasSubstr("### T Table VII"));
  EXPECT_THAT(readme, HasSubstr("[figures/togashi_fig6.csv](figures/togashi_fig6.csv)"));
  if (outputs.svg_written) {
    EXPECT_THAT(readme, HasSubstr("![T Fig. 6: error vs spacing](figures/togashi_fig6.svg)"));
    EXPECT_THAT(readme, HasSubstr("![T Fig. 8 \\[signals\\]](figures/togashi_fig8.svg)"));
  }
  EXPECT_THAT(readme, HasSubstr("[report.html](report.html)"));
  EXPECT_EQ(read_text(dir / "tables/togashi_table6.csv"), "antennas,RMS [m]\n8,0.61\n4 <b>,\n");
  fs::remove_all(dir.parent_path());
}

TEST(ExperimentOutputs, WithoutGnuplotSkipsSvgAndSaysSo) {
  const fs::path dir = fresh_dir("no_gnuplot");
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", (dir / "no-bin").c_str(), 1);
  const ExperimentOutputs outputs = write_experiment_outputs(sample_report(), dir);
  ::setenv("PATH", old_path.c_str(), 1);
  EXPECT_FALSE(outputs.svg_written);
  ASSERT_EQ(outputs.messages.size(), 1U);
  EXPECT_THAT(outputs.messages.front(), HasSubstr("gnuplot was not found"));
  EXPECT_FALSE(fs::exists(dir / "figures/togashi_fig6.svg"));
  EXPECT_TRUE(fs::exists(dir / "figures/togashi_fig6.csv"));
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  const std::string readme = read_text(dir / "README.md");
  EXPECT_THAT(readme, HasSubstr("SVG figures were not drawn: gnuplot was not found on PATH"));
  EXPECT_THAT(readme, Not(HasSubstr(".svg)")));
  fs::remove_all(dir);
}

TEST(ExperimentOutputs, RejectsDuplicateIdsBeforeWritingAnything) {
  const fs::path dir = fresh_dir("duplicate") / "out";
  ExperimentReport report = sample_report();
  report.figures[1].id = report.figures[0].id;
  EXPECT_THROW(write_experiment_outputs(report, dir), InternalError);
  EXPECT_FALSE(fs::exists(dir));
  fs::remove_all(dir.parent_path());
}

TEST(ExperimentHtml, EscapesTextAndKeepsTheScriptClosedOnce) {
  const fs::path dir = fresh_dir("html");
  write_experiment_outputs(sample_report(), dir);
  const std::string html = read_text(dir / "report.html");
  EXPECT_THAT(html, HasSubstr("<title>Togashi &lt;/script&gt; &amp; &lt;b&gt;reproduction&lt;/b&gt;"
                              "</title>"));
  EXPECT_THAT(html, HasSubstr("<h1>Togashi &lt;/script&gt; &amp; &lt;b&gt;"));
  EXPECT_THAT(html, HasSubstr("<td>4 &lt;b&gt;</td><td class=\"num\">\u2013</td>"));
  EXPECT_THAT(html,
              HasSubstr("<div class=\"msg\">T eq. (2) sign &amp; direction: see docs.</div>"));
  EXPECT_THAT(html, Not(HasSubstr("<b>reproduction")));
  // After the figure data starts, the only "</script>" is the element's own end tag.
  const auto data = html.find("const tagnavFigures = ");
  ASSERT_NE(data, std::string::npos);
  const std::string tail = html.substr(data);
  EXPECT_EQ(tail.find("</script>"), tail.rfind("</script>"));
  EXPECT_THAT(html, HasSubstr("id=\"table-togashi_table6\""));
  EXPECT_THAT(html, HasSubstr("id=\"table-togashi_table7\""));
  fs::remove_all(dir);
}

TEST(ExperimentHtml, PlotlyFiguresCarryEverySeriesDashesSpreadAndLogAxes) {
  const fs::path dir = fresh_dir("html_json");
  ExperimentReport report = sample_report();
  report.figures[0].title = "Fig. </script><!-- <script>";
  write_experiment_outputs(report, dir);
  const std::string html = read_text(dir / "report.html");
  const nlohmann::json figures = page_figures(html);
  ASSERT_TRUE(figures.is_object());
  ASSERT_EQ(figures.size(), 2U);
  const auto& spacing = figures.at("togashi_fig6");
  EXPECT_EQ(spacing["layout"]["title"]["text"], "Fig. </script><!-- <script>");
  EXPECT_EQ(spacing["layout"]["yaxis"]["type"], "log");
  EXPECT_EQ(spacing["layout"]["xaxis"]["type"], "linear");
  ASSERT_EQ(spacing["data"].size(), 2U);
  const auto& ours = spacing["data"][0];
  const auto& paper = spacing["data"][1];
  EXPECT_EQ(ours["name"], "tagnav");
  EXPECT_EQ(ours["line"]["dash"], "solid");
  EXPECT_TRUE(ours["y"][1].is_null());                                    // NaN is a gap
  EXPECT_DOUBLE_EQ(ours["error_y"]["array"][2].get<double>(), 0.5);       // 2.5 - 2
  EXPECT_DOUBLE_EQ(ours["error_y"]["arrayminus"][2].get<double>(), 0.5);  // 2 - 1.5
  EXPECT_EQ(paper["name"], "T Fig. 6 (published)");
  EXPECT_EQ(paper["line"]["dash"], "dash");
  EXPECT_FALSE(paper.contains("error_y"));
  EXPECT_NE(paper["marker"]["symbol"], ours["marker"]["symbol"]);
  EXPECT_EQ(figures.at("togashi_fig8")["data"].size(), 1U);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tagnav::report
