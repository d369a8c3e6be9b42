#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "unit/report/figure_samples.hpp"

namespace tagnav::report {
namespace {

using testing_samples::make_series;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Table small_table() {
  Table table;
  table.id = "song_table3";
  table.title = "S Table 3: straight | tunnel";
  table.columns = {"method", "RMS [m]", "note"};
  table.rows = {{std::string("tagnav"), 1.234, std::string("a, b")},
                {std::string("S (published)"), kNaN, std::string("say \"hi\"")},
                {std::string("dr"), 0.5, std::string(" lead")}};
  table.precision = 2;
  table.caption = "Seeds 1-10, *mean* over runs.";
  return table;
}

TEST(TableMarkdown, WritesHeadingAlignedColumnsDashForNaNAndCaption) {
  std::ostringstream out;
  write_table_markdown(small_table(), out);
  // Numeric-only columns are right-aligned; '|' in text is escaped; NaN shows an en dash.
  EXPECT_EQ(out.str(),
            "### S Table 3: straight \\| tunnel\n"
            "\n"
            "| method | RMS [m] | note |\n"
            "| --- | ---: | --- |\n"
            "| tagnav | 1.23 | a, b |\n"
            "| S (published) | \u2013 | say \"hi\" |\n"
            "| dr | 0.50 |  lead |\n"
            "\n"
            "Seeds 1-10, *mean* over runs.\n");
}

TEST(TableCsv, QuotesPerRfc4180AndLeavesNaNEmpty) {
  std::ostringstream out;
  write_table_csv(small_table(), out);
  EXPECT_EQ(out.str(),
            "method,RMS [m],note\n"
            "tagnav,1.234,\"a, b\"\n"
            "S (published),,\"say \"\"hi\"\"\"\n"
            "dr,0.5,\" lead\"\n");
}

TEST(TableCsv, NumbersReadBackBitExact) {
  const std::vector<double> values = {0.1,
                                      1.0 / 3.0,
                                      -2.5e17,
                                      123456789.123456789,
                                      std::nextafter(1.0, 2.0),
                                      std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::max(),
                                      -0.0};
  Table table;
  table.id = "round_trip";
  table.columns = {"value"};
  for (const double value : values) table.rows.push_back({value});
  std::ostringstream out;
  write_table_csv(table, out);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "value");
  for (const double expected : values) {
    ASSERT_TRUE(std::getline(in, line));
    double parsed = kNaN;
    const auto result = std::from_chars(line.data(), line.data() + line.size(), parsed);
    ASSERT_EQ(result.ptr, line.data() + line.size()) << line;
    EXPECT_EQ(parsed, expected) << line;
    EXPECT_EQ(std::signbit(parsed), std::signbit(expected)) << line;
  }
}

TEST(FigureCsv, WritesOneRowPerPointInLongFormat) {
  Figure figure;
  figure.id = "fig6";
  Series ours = make_series("tagnav, 8 antennas", {0.5, 1}, {1.25, kNaN}, {1, kNaN}, {1.5, kNaN});
  Series paper = make_series("T Fig. 6", {0.5, 1}, {0.9, 1.75});
  paper.published = true;
  figure.series = {ours, paper};
  std::ostringstream out;
  write_figure_csv(figure, out);
  EXPECT_EQ(out.str(),
            "series,x,y,y_low,y_high,published\n"
            "\"tagnav, 8 antennas\",0.5,1.25,1,1.5,0\n"
            "\"tagnav, 8 antennas\",1,,,,0\n"
            "T Fig. 6,0.5,0.9,,,1\n"
            "T Fig. 6,1,1.75,,,1\n");
}

TEST(Writers, CheckTheirInputFirst) {
  Table table = small_table();
  table.rows[0].pop_back();
  std::ostringstream out;
  EXPECT_THROW(write_table_markdown(table, out), InternalError);
  EXPECT_THROW(write_table_csv(table, out), InternalError);
  Figure figure;
  figure.id = "Bad Id";
  figure.series = {make_series("a", {1}, {1})};
  EXPECT_THROW(write_figure_csv(figure, out), InternalError);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace tagnav::report
