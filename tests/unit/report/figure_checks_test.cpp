#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "unit/report/figure_samples.hpp"

namespace tagnav::report {
namespace {

using ::testing::HasSubstr;
using testing_samples::make_series;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Figure good_figure() {
  Figure figure;
  figure.id = "togashi_fig6_error-vs-spacing";
  figure.title = "T Fig. 6";
  Series ours =
      make_series("tagnav", {0.5, 1, 2}, {1.0, kNaN, 3.0}, {0.8, kNaN, 2.5}, {1.2, kNaN, 3.5});
  Series paper = make_series("T Fig. 6 (published)", {0.5, 1, 2}, {0.9, 1.8, 2.7});
  paper.published = true;
  figure.series = {ours, paper};
  return figure;
}

Table good_table() {
  Table table;
  table.id = "song_table3";
  table.columns = {"method", "RMS [m]"};
  table.rows = {{std::string("tagnav"), 1.5}, {std::string("S (published)"), kNaN}};
  return table;
}

// Runs validate on a broken copy and returns the InternalError's message ("" if none thrown).
template <typename T>
std::string rejection(const T& item) {
  try {
    validate(item);
  } catch (const InternalError& error) {
    return error.what();
  }
  return "";
}

TEST(FigureValidate, AcceptsAWellFormedFigureWithGapsAndSpread) {
  EXPECT_NO_THROW(validate(good_figure()));
}

TEST(FigureValidate, RejectsIdsThatAreNotPortableFileStems) {
  for (const std::string id : {"", "Fig6", "fig 6", "fig/6", "fig.6", "fig\xc3\xa9"}) {
    Figure figure = good_figure();
    figure.id = id;
    EXPECT_THAT(rejection(figure), HasSubstr("must match [a-z0-9_-]+")) << "id '" << id << "'";
  }
}

TEST(FigureValidate, RejectsXAndYOfDifferentLength) {
  Figure figure = good_figure();
  figure.series[1].x.push_back(4.0);
  EXPECT_THAT(rejection(figure), HasSubstr("x has 4 values, y has 3"));
}

TEST(FigureValidate, RejectsHalfASpread) {
  Figure figure = good_figure();
  figure.series[0].y_high.clear();
  EXPECT_THAT(rejection(figure), HasSubstr("both y_low and y_high"));
}

TEST(FigureValidate, RejectsSpreadsOfTheWrongLength) {
  Figure low = good_figure();
  low.series[0].y_low.pop_back();
  EXPECT_THAT(rejection(low), HasSubstr("y_low has 2 values, y has 3"));
  Figure high = good_figure();
  high.series[0].y_high.push_back(9.0);
  EXPECT_THAT(rejection(high), HasSubstr("y_high has 4 values, y has 3"));
}

TEST(FigureValidate, RejectsYOutsideItsSpread) {
  Figure below = good_figure();
  below.series[0].y_low[0] = 1.1;  // above y = 1.0
  EXPECT_THAT(rejection(below), HasSubstr("point 0 needs y_low <= y <= y_high"));
  Figure above = good_figure();
  above.series[0].y_high[2] = 2.9;  // below y = 3.0
  EXPECT_THAT(rejection(above), HasSubstr("point 2 needs y_low <= y <= y_high"));
}

TEST(FigureValidate, AcceptsAMeanRoundedJustOutsideItsSpread) {
  // Three seeds with the same error: the floating-point mean lands one ulp above them.
  const double seed = 0.1;
  const double mean = (seed + seed + seed) / 3.0;
  ASSERT_GT(mean, seed);
  Figure figure = good_figure();
  figure.series[0].y[0] = mean;
  figure.series[0].y_low[0] = seed;
  figure.series[0].y_high[0] = seed;
  EXPECT_NO_THROW(validate(figure));
  figure.series[0].y[0] = seed * (1 + 1e-6);  // far beyond rounding: a wrong bound
  EXPECT_THAT(rejection(figure), HasSubstr("point 0 needs y_low <= y <= y_high, got 0.1, "));
}

TEST(FigureValidate, RejectsNonFiniteAbscissae) {
  Figure figure = good_figure();
  figure.series[1].x[1] = kNaN;
  EXPECT_THAT(rejection(figure), HasSubstr("x[1] is not finite"));
}

TEST(FigureValidate, RejectsNoSeriesUnnamedAndDuplicateSeries) {
  Figure none = good_figure();
  none.series.clear();
  EXPECT_THAT(rejection(none), HasSubstr("has no series"));
  Figure unnamed = good_figure();
  unnamed.series[0].name.clear();
  EXPECT_THAT(rejection(unnamed), HasSubstr("needs a name"));
  Figure twice = good_figure();
  twice.series[1].name = twice.series[0].name;
  EXPECT_THAT(rejection(twice), HasSubstr("two series are named 'tagnav'"));
}

TEST(TableValidate, AcceptsAWellFormedTable) { EXPECT_NO_THROW(validate(good_table())); }

TEST(TableValidate, RejectsBadIdsRowWidthsColumnsAndPrecision) {
  Table id = good_table();
  id.id = "Song Table 3";
  EXPECT_THAT(rejection(id), HasSubstr("must match [a-z0-9_-]+"));
  Table width = good_table();
  // A fresh three-cell row rather than push_back: GCC 12 at -O2 reports a false
  // maybe-uninitialized on the reallocating move of std::variant<std::string, double>.
  width.rows[1] = {width.rows[1][0], width.rows[1][1], Cell{2.0}};
  EXPECT_THAT(rejection(width), HasSubstr("row 1 has 3 cells for 2 columns"));
  Table columns = good_table();
  columns.columns.clear();
  columns.rows.clear();
  EXPECT_THAT(rejection(columns), HasSubstr("has no columns"));
  Table precision = good_table();
  precision.precision = -1;
  EXPECT_THAT(rejection(precision), HasSubstr("precision -1 is outside 0..17"));
}

}  // namespace
}  // namespace tagnav::report
