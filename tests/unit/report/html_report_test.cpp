#include "tagnav/report/html_report.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <sstream>

#include "tagnav/core/error.hpp"

namespace tagnav::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

io::Dataset small_dataset() {
  io::Dataset dataset;
  geo::RoadSpec road;
  road.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 0, 0)};
  road.lane_widths_m = {3.5, 3.5};
  dataset.meta.road = road;
  dataset.tags = site::TagDatabase({site::Tag{1, Eigen::Vector3d(10, -3.5, 0.5), {}, {}, 0},
                                    site::Tag{2, Eigen::Vector3d(10, 3.5, 0.5), {}, {}, 2}});
  for (int i = 0; i <= 10; ++i) {
    io::GroundTruthRecord gt;
    gt.t = i;
    gt.position = Eigen::Vector3d(10.0 * i, -1.75, 0);
    gt.lane = 0;
    dataset.groundtruth.push_back(gt);
  }
  dataset.rfid = {io::RfidRecord{0.5, 0, 1, -70.0}, io::RfidRecord{0.7, 1, 2, -72.0}};
  return dataset;
}

MethodResult method(const std::string& name) {
  MethodResult result;
  result.name = name;
  for (int i = 0; i <= 10; ++i) {
    estimators::Estimate estimate;
    estimate.t = i;
    estimate.position = Eigen::Vector3d(10.0 * i, -1.0, 0);
    estimate.lane = 0;
    result.estimates.push_back(estimate);
    result.error_time_s.push_back(i);
    result.error_m.push_back(0.75);
  }
  result.summary = {{"RMS [m]", 0.75}, {"lane rate", 1.0}};
  return result;
}

std::string render(const ReportInput& input) {
  std::ostringstream out;
  write_html_report(input, out);
  return out.str();
}

TEST(HtmlReport, IsOneSelfContainedDocumentWithEveryFigure) {
  const io::Dataset dataset = small_dataset();
  ReportInput input;
  input.dataset = &dataset;
  input.methods = {method("alpha"), method("beta")};
  const std::string html = render(input);
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  for (const char* id : {"fig-map", "fig-error", "fig-cdf", "fig-lane", "fig-lanep",
                         "fig-consistency", "fig-signals"}) {
    EXPECT_THAT(html, HasSubstr(std::string("id=\"") + id + "\""));
  }
  // plotly.js itself is inlined (no <script src=...>), so the page opens offline.
  EXPECT_THAT(html, HasSubstr("Plotly.newPlot"));
  EXPECT_THAT(html, Not(HasSubstr("<script src")));
  EXPECT_GT(html.size(), 1'000'000u) << "plotly.js bundle missing from the page";
  EXPECT_THAT(html, HasSubstr("<tr><td>alpha</td><td>0.7500</td><td>1.000</td></tr>"));
  EXPECT_THAT(html, HasSubstr("\"name\":\"ground truth\""));
  EXPECT_THAT(html, HasSubstr("\"name\":\"tags\""));
}

TEST(HtmlReport, DrawsLaneProbabilitiesAndNeesWithThe95PercentLine) {
  const io::Dataset dataset = small_dataset();
  ReportInput input;
  input.dataset = &dataset;
  MethodResult with = method("hmm");
  for (auto& estimate : with.estimates) estimate.lane_prob = 0.875;
  with.nees.assign(with.error_m.size(), 2.5);
  with.nees[3] = std::numeric_limits<double>::quiet_NaN();  // an epoch without covariance
  input.methods = {with};
  const std::string html = render(input);
  EXPECT_THAT(html, HasSubstr("Probability of the reported lane over time"));
  EXPECT_THAT(html, HasSubstr("0.875"));
  EXPECT_THAT(html, HasSubstr("\"name\":\"95 % ellipse (NEES 5.99)\""));
  EXPECT_THAT(html, HasSubstr("5.991464547107979"));
  // The NaN epoch is left out (JSON has no NaN): 10 of the 11 epochs are drawn.
  EXPECT_THAT(html, HasSubstr("[2.5,2.5,2.5,2.5,2.5,2.5,2.5,2.5,2.5,2.5]"));
  // plotly.js itself says NaN; the figures' JSON must not.
  EXPECT_THAT(html.substr(html.find("const tagnavFigures")), Not(HasSubstr("NaN")));
}

TEST(HtmlReport, ExplainsMissingGroundTruthAndMethodsWithoutFix) {
  io::Dataset dataset = small_dataset();
  dataset.groundtruth.clear();
  ReportInput input;
  input.dataset = &dataset;
  MethodResult empty;
  empty.name = "nofix";
  empty.messages = {"no fix at all"};
  input.methods = {empty};
  const std::string html = render(input);
  EXPECT_THAT(html, HasSubstr("no groundtruth.csv"));
  EXPECT_THAT(html, HasSubstr("<summary>nofix: no fix at all</summary>"));
  EXPECT_THAT(html, HasSubstr("<tr><td>nofix</td></tr>"));
}

TEST(HtmlReport, EscapesNamesInMarkupAndScript) {
  const io::Dataset dataset = small_dataset();
  ReportInput input;
  input.dataset = &dataset;
  input.methods = {method("</script><b>x")};
  const std::string html = render(input);
  EXPECT_THAT(html, HasSubstr("&lt;/script&gt;&lt;b&gt;x"));
  EXPECT_THAT(html, HasSubstr("<\\/script><b>x"));  // inside the JSON: cannot close the element
}

TEST(HtmlReport, RequiresADataset) {
  ReportInput input;
  std::ostringstream out;
  EXPECT_THROW(write_html_report(input, out), InternalError);
}

}  // namespace
}  // namespace tagnav::report
