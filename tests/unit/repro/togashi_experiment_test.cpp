// reproduce_togashi(): the experiment list, Table V against T's published values, the
// structure of a small figure run, and unknown ids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::repro {
namespace {

double number_at(const report::Table& table, std::size_t row, std::size_t column) {
  return std::get<double>(table.rows.at(row).at(column));
}

const report::Figure* find_figure(const report::ExperimentReport& report, const std::string& id) {
  const auto it = std::find_if(report.figures.begin(), report.figures.end(),
                               [&](const report::Figure& f) { return f.id == id; });
  return it == report.figures.end() ? nullptr : &*it;
}

// Every series is well formed: equal lengths, spread around the value where both exist.
void expect_well_formed(const report::Figure& figure) {
  EXPECT_FALSE(figure.series.empty()) << figure.id;
  for (const report::Series& s : figure.series) {
    ASSERT_EQ(s.x.size(), s.y.size()) << figure.id << ": " << s.name;
    if (!s.y_low.empty()) {
      ASSERT_EQ(s.y_low.size(), s.y.size()) << s.name;
      ASSERT_EQ(s.y_high.size(), s.y.size()) << s.name;
      for (std::size_t i = 0; i < s.y.size(); ++i) {
        if (std::isnan(s.y[i])) continue;
        EXPECT_LE(s.y_low[i], s.y[i]) << s.name << " at " << s.x[i];
        EXPECT_GE(s.y_high[i], s.y[i]) << s.name << " at " << s.x[i];
      }
    }
    for (const double x : s.x) EXPECT_TRUE(std::isfinite(x)) << s.name;
  }
}

TEST(TogashiExperiments, ListsEveryExperimentOfThePaper) {
  std::set<std::string> ids;
  for (const ExperimentInfo& info : togashi_experiments()) {
    ids.insert(info.id);
    EXPECT_FALSE(info.description.empty()) << info.id;
  }
  EXPECT_EQ(ids,
            (std::set<std::string>{"fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "table5"}));
}

// T Table V prints 3 significant digits.
constexpr double kTableVRelativeTolerance = 0.005;

TEST(TogashiExperiments, Table5MatchesTheFreeSpaceDistancesOfThePaper) {
  ReproOptions options;
  options.only = {"table5"};
  const report::ExperimentReport report = reproduce_togashi(options);
  EXPECT_TRUE(report.figures.empty());
  ASSERT_EQ(report.tables.size(), 1u);
  const report::Table& table = report.tables.front();
  EXPECT_EQ(table.id, "togashi_table5");
  ASSERT_EQ(table.rows.size(), 5u);  // -110 .. -70 dBm
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    ASSERT_EQ(table.rows[r].size(), table.columns.size());
    for (const std::size_t ours : {1u, 4u}) {
      const double published = number_at(table, r, ours + 1);
      EXPECT_NEAR(number_at(table, r, ours), published, kTableVRelativeTolerance * published)
          << "row " << r << " column " << ours;
    }
    // A 1 dB rise shortens every distance by 10^(-1/20): -10.9 %.
    EXPECT_NEAR(number_at(table, r, 6), 100.0 * (std::pow(10.0, -0.05) - 1.0), 1e-9);
  }
  EXPECT_DOUBLE_EQ(number_at(table, 4, 0), -70.0);
  EXPECT_DOUBLE_EQ(number_at(table, 4, 1), 1.0);  // r(1) = -70 dBm <-> 1 m exactly
}

TEST(TogashiExperiments, UnknownExperimentIsAnErrorNamingTheKnownOnes) {
  ReproOptions options;
  options.only = {"fig11"};
  try {
    (void)reproduce_togashi(options);
    FAIL() << "expected tagnav::Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("fig11"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("fig10"), std::string::npos);
  }
  options.only = {};
  options.seeds = {};
  EXPECT_THROW((void)reproduce_togashi(options), Error);
}

TEST(SlowTogashiRepro, Fig9RunHasBothAntennaCountsAndPublishedValues) {
  // GIVEN one seed on two threads, with progress reported
  ReproOptions options;
  options.seeds = {3};
  options.threads = 2;
  options.only = {"fig9"};
  std::vector<double> fractions;
  options.progress = [&](std::string_view experiment, double fraction) {
    EXPECT_EQ(experiment, "fig9");
    fractions.push_back(fraction);
  };
  // WHEN fig9 runs
  const report::ExperimentReport report = reproduce_togashi(options);
  // THEN progress went up to 1, once per drive (5 spacings)
  ASSERT_EQ(fractions.size(), 5u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  // AND the figure has one series per spacing at 4 and 8 antennas, with a fix at each
  const report::Figure* figure = find_figure(report, "togashi_fig9_antennas");
  ASSERT_NE(figure, nullptr);
  expect_well_formed(*figure);
  std::size_t ours = 0;
  std::size_t published = 0;
  for (const report::Series& s : figure->series) {
    if (s.published) {
      ++published;
      continue;
    }
    ++ours;
    ASSERT_EQ(s.x, (std::vector<double>{4.0, 8.0})) << s.name;
    for (const double y : s.y) EXPECT_TRUE(std::isfinite(y)) << s.name;  // 0.25-5 m: fixes
  }
  EXPECT_EQ(ours, 5u);
  EXPECT_EQ(published, 1u);
  // AND the table has the published column beside ours, one row per spacing and an average
  ASSERT_EQ(report.tables.size(), 1u);
  const report::Table& table = report.tables.front();
  EXPECT_EQ(table.rows.size(), 6u);
  EXPECT_EQ(table.columns.back(), "published [%]");
  EXPECT_FALSE(report.summary.empty());
  EXPECT_FALSE(report.messages.empty());
}

}  // namespace
}  // namespace tagnav::repro
