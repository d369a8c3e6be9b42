// The HTML report's plot labelling (plotly.js 3 draws only {text: ...} titles) and the PCRB
// curves beside the error over time (docs/bound.md).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

#include "tagnav/report/html_report.hpp"

namespace tagnav::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

io::Dataset straight_dataset() {
  io::Dataset dataset;
  geo::RoadSpec road;
  road.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 0, 0)};
  road.lane_widths_m = {3.5};
  dataset.meta.road = road;
  dataset.tags = site::TagDatabase({site::Tag{1, Eigen::Vector3d(10, -2.0, 0.0), {}, {}, 0}});
  for (int i = 0; i <= 4; ++i) {
    io::GroundTruthRecord gt;
    gt.t = i;
    gt.position = Eigen::Vector3d(10.0 * i, 0, 0);
    dataset.groundtruth.push_back(gt);
  }
  return dataset;
}

std::string render(const ReportInput& input) {
  std::ostringstream out;
  write_html_report(input, out);
  return out.str();
}

TEST(HtmlReportLabels, EveryFigureHasTitleObjectsAndAxisUnits) {
  const io::Dataset dataset = straight_dataset();
  ReportInput input;
  input.dataset = &dataset;
  const std::string page = render(input);
  // The figures' JSON (the inlined plotly.js bundle before it is not ours to check).
  const auto start = page.find("const tagnavFigures = ");
  ASSERT_NE(start, std::string::npos);
  const std::string html = page.substr(start);
  // No plain-string titles (plotly.js 3 ignores them): every title is {"text": ...}.
  EXPECT_THAT(html, Not(HasSubstr("\"title\":\"")));
  for (const char* label :
       {"Road, tags and trajectories (ENU)", "east [m]", "north [m]", "time t [s]",
        "horizontal error [m] (log scale)", "share of epochs [-]", "lane index [-]",
        "received packets [1/s]", "Cumulative distribution of the horizontal error"}) {
    EXPECT_THAT(html, HasSubstr(std::string("\"title\":{\"text\":\"") + label + "\"}")) << label;
  }
  EXPECT_THAT(html, HasSubstr("\"scaleanchor\":\"x\",\"scaleratio\":1"));
  EXPECT_THAT(html, Not(HasSubstr("PCRB filtering")));  // no bound given, none drawn
}

TEST(HtmlReportLabels, DrawsTheBoundBesideTheErrors) {
  const io::Dataset dataset = straight_dataset();
  bound::BoundResult bound;
  for (int i = 0; i <= 4; ++i) {
    bound::EpochBound e;
    e.t = i;
    e.horizontal_m = 0.5;
    e.smooth_horizontal_m = 0.25;
    bound.epochs.push_back(e);
  }
  ReportInput input;
  input.dataset = &dataset;
  input.bound = &bound;
  input.bound_source = "test bound";
  const std::string html = render(input);
  EXPECT_THAT(html, HasSubstr("\"name\":\"PCRB filtering, 1-sigma (test bound)\""));
  EXPECT_THAT(html, HasSubstr("\"name\":\"PCRB smoothing, 1-sigma (test bound)\""));
  EXPECT_THAT(html, HasSubstr("\"y\":[0.5,0.5,0.5,0.5,0.5]"));
  EXPECT_THAT(html, HasSubstr("with the posterior Cramer-Rao bound"));
}

}  // namespace
}  // namespace tagnav::report
