#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "unit/report/figure_samples.hpp"

namespace tagnav::report {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_samples::fresh_dir;
using testing_samples::make_series;
using testing_samples::read_text;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Figure sample_figure() {
  Figure figure;
  figure.id = "togashi_fig6";
  figure.title = "T Fig. 6: error & spacing <8 antennas>";
  figure.x_label = "tag spacing [m]";
  figure.y_label = "error_rms [m]";  // '_' must stay literal (gnuplot enhanced text)
  figure.log_x = true;
  figure.log_y = true;
  Series ours = make_series("tagnav", {0.5, 1, 2, 4}, {0.4, 0.8, 1.6, 3.2}, {0.3, 0.6, 1.2, 2.4},
                            {0.5, 1.0, 2.0, 4.0});
  Series gap = make_series("no fix at 2 m", {0.5, 1, 2, 4}, {0.5, 0.9, kNaN, 3.5});
  gap.style = Series::Style::kLines;
  Series paper = make_series("T Fig. 6", {0.5, 1, 2, 4}, {0.45, 0.7, 1.5, 3.0});
  paper.published = true;
  Series points = make_series("single runs", {0.7, 1.4}, {0.6, 1.1});
  points.style = Series::Style::kPoints;
  figure.series = {ours, gap, paper, points};
  return figure;
}

// The body of the gnuplot plot group whose <title> is `name` (one per plotted series). Plain
// string search: std::regex trips GCC 12's -Wmaybe-uninitialized at -O1 (the ASan build).
std::vector<std::string> plot_groups(const std::string& svg, const std::string& name) {
  const std::string group = "<g id=\"gnuplot_plot_";
  std::vector<std::string> groups;
  for (auto begin = svg.find(group); begin != std::string::npos;) {
    const auto next = svg.find(group, begin + 1);
    const std::string body = svg.substr(begin, next == std::string::npos ? next : next - begin);
    const auto title = body.find("<title>");
    const auto title_end = body.find("</title>");
    if (title != std::string::npos && title_end != std::string::npos &&
        body.substr(title + 7, title_end - title - 7) == name)
      groups.push_back(body);
    begin = next;
  }
  return groups;
}

// XML-ish well-formedness: every element closed in order (comments, <?..?> and CDATA aside).
bool tags_balanced(const std::string& svg) {
  std::vector<std::string> open;
  for (std::size_t pos = svg.find('<'); pos != std::string::npos; pos = svg.find('<', pos + 1)) {
    if (svg.compare(pos, 2, "<?") == 0 || svg.compare(pos, 2, "<!") == 0) continue;
    const std::size_t end = svg.find('>', pos);
    if (end == std::string::npos) return false;
    const std::string tag = svg.substr(pos + 1, end - pos - 1);
    if (tag.empty()) return false;
    if (tag.front() == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return false;
      open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(tag.substr(0, tag.find_first_of(" \t\n")));
    }
  }
  return open.empty();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

TEST(FigureSvg, GnuplotDrawsEverySeriesWithLabelsAndEscapedTitle) {
  if (!svg_figures_available()) GTEST_SKIP() << "gnuplot not on PATH (Debian gnuplot-nox)";
  const fs::path dir = fresh_dir("svg");
  const fs::path path = dir / "fig.svg";
  write_figure_svg(sample_figure(), path);
  const std::string svg = read_text(path);
  ASSERT_THAT(svg, HasSubstr("<svg"));
  EXPECT_TRUE(tags_balanced(svg));
  EXPECT_THAT(svg, HasSubstr("<text>tag spacing [m]</text>"));
  EXPECT_THAT(svg, HasSubstr("<text>error_rms [m]</text>"));
  // XML needs only '&' and '<' escaped in text; gnuplot leaves '>' as it is.
  EXPECT_THAT(svg, HasSubstr("T Fig. 6: error &amp; spacing &lt;8 antennas>"));
  // One plot group per series, each with a drawn path; published series are marked so.
  for (const char* name : {"tagnav", "no fix at 2 m", "T Fig. 6 (published)", "single runs"}) {
    const auto groups = plot_groups(svg, name);
    ASSERT_EQ(groups.size(), 1U) << name;
    EXPECT_THAT(groups.front(), ::testing::AnyOf(HasSubstr("<path"), HasSubstr("<use"))) << name;
  }
  EXPECT_THAT(plot_groups(svg, "T Fig. 6 (published)").front(), HasSubstr("stroke-dasharray"));
  EXPECT_THAT(plot_groups(svg, "tagnav").front(), ::testing::Not(HasSubstr("stroke-dasharray")));
  fs::remove_all(dir);
}

TEST(FigureSvg, NaNBreaksTheCurve) {
  if (!svg_figures_available()) GTEST_SKIP() << "gnuplot not on PATH (Debian gnuplot-nox)";
  const fs::path dir = fresh_dir("svg_gap");
  Figure figure = sample_figure();
  figure.series = {figure.series[1]};  // kLines with a NaN at x = 2
  write_figure_svg(figure, dir / "gap.svg");
  figure.series[0].y[2] = 1.7;
  write_figure_svg(figure, dir / "nogap.svg");
  const auto with_gap = plot_groups(read_text(dir / "gap.svg"), "no fix at 2 m");
  const auto without = plot_groups(read_text(dir / "nogap.svg"), "no fix at 2 m");
  ASSERT_EQ(with_gap.size(), 1U);
  ASSERT_EQ(without.size(), 1U);
  // A gap starts a new sub-path ("M"): one more move-to than the unbroken curve.
  EXPECT_EQ(count(with_gap.front(), " M") + count(with_gap.front(), "'M"),
            count(without.front(), " M") + count(without.front(), "'M") + 1);
  fs::remove_all(dir);
}

TEST(FigureSvg, FigureWithoutAnyPointStillGetsAxes) {
  if (!svg_figures_available()) GTEST_SKIP() << "gnuplot not on PATH (Debian gnuplot-nox)";
  const fs::path dir = fresh_dir("svg_empty");
  Figure figure = sample_figure();
  figure.series = {make_series("no fix at all", {1, 2}, {kNaN, kNaN})};
  write_figure_svg(figure, dir / "empty.svg");
  const std::string svg = read_text(dir / "empty.svg");
  EXPECT_THAT(svg, HasSubstr(">no data</"));
  EXPECT_EQ(plot_groups(svg, "no fix at all").size(), 1U);
  fs::remove_all(dir);
}

// Replaces PATH for one test, so that a fake or absent gnuplot is what the writer finds.
class ScopedPath {
 public:
  explicit ScopedPath(const std::string& path)
      : old_(std::getenv("PATH") ? std::getenv("PATH") : "") {
    ::setenv("PATH", path.c_str(), 1);
  }
  ~ScopedPath() { ::setenv("PATH", old_.c_str(), 1); }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;

 private:
  std::string old_;
};

void write_fake_gnuplot(const fs::path& dir, const std::string& body) {
  const fs::path script = dir / "gnuplot";
  std::ofstream(script) << "#!/bin/sh\n" << body << '\n';
  fs::permissions(script, fs::perms::owner_all);
}

TEST(FigureSvg, MissingGnuplotIsReportedAndNothingWritten) {
  const fs::path dir = fresh_dir("svg_missing");
  const ScopedPath path((dir / "empty-bin").string());
  EXPECT_FALSE(svg_figures_available());
  try {
    write_figure_svg(sample_figure(), dir / "fig.svg");
    ADD_FAILURE() << "no error without gnuplot";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("gnuplot-nox"));
  }
  EXPECT_FALSE(fs::exists(dir / "fig.svg"));
  fs::remove_all(dir);
}

TEST(FigureSvg, GnuplotFailureCarriesItsStderrAndLeavesNoFile) {
  const fs::path dir = fresh_dir("svg_fail");
  // Exits before reading its input: a large script must give EPIPE, not kill us by SIGPIPE.
  write_fake_gnuplot(dir, "echo 'line 7: unknown terminal' >&2\nexit 3");
  const ScopedPath path(dir.string());
  EXPECT_TRUE(svg_figures_available());
  Figure figure = sample_figure();
  constexpr int kPoints = 100000;  // ~2 MB of script, far beyond any socket buffer
  for (int i = 0; i < kPoints; ++i) {
    figure.series[0].x.push_back(5.0 + i);
    figure.series[0].y.push_back(1.0);
    figure.series[0].y_low.push_back(1.0);
    figure.series[0].y_high.push_back(1.0);
  }
  try {
    write_figure_svg(figure, dir / "fig.svg");
    ADD_FAILURE() << "no error from a failing gnuplot";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("exit 3"));
    EXPECT_THAT(error.what(), HasSubstr("line 7: unknown terminal"));
    EXPECT_THAT(error.what(), HasSubstr("togashi_fig6"));
  }
  EXPECT_FALSE(fs::exists(dir / "fig.svg"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tagnav::report
