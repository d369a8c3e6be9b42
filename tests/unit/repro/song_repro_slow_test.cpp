// reproduce_song: report structure (rows, published columns, no NaN where a value exists) and
// the papers' qualitative results on fixed seeds (S Table 1: LS-SVM better than the
// propagation model in every channel, the propagation model worst in the tunnel; S Table 3:
// Fusion-EKF and FUKF far better than DR and RFID-EKF). Label `slow`: tens of seconds in
// Debug, so not built under ASan (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::repro {
namespace {

const report::Table& table_named(const report::ExperimentReport& r, const std::string& id) {
  for (const auto& t : r.tables) {
    if (t.id == id) return t;
  }
  throw std::runtime_error("no table " + id);
}

std::size_t column(const report::Table& t, const std::string& name) {
  for (std::size_t i = 0; i < t.columns.size(); ++i) {
    if (t.columns[i] == name) return i;
  }
  throw std::runtime_error("table " + t.id + " has no column '" + name + "'");
}

double number(const report::Table& t, std::size_t row, const std::string& name) {
  return std::get<double>(t.rows.at(row).at(column(t, name)));
}

std::string text(const report::Table& t, std::size_t row, const std::string& name) {
  return std::get<std::string>(t.rows.at(row).at(column(t, name)));
}

// Every table and figure passes the writers' shape checks.
void expect_valid(const report::ExperimentReport& r) {
  for (const auto& t : r.tables) EXPECT_NO_THROW(report::validate(t)) << t.id;
  for (const auto& f : r.figures) EXPECT_NO_THROW(report::validate(f)) << f.id;
}

// S Table 1 on one seed: three situations, published columns with S's values, finite figures,
// LS-SVM's residual STD below the propagation model's everywhere (S: by a factor 1.9-2.6) and
// the propagation model worst in the tunnel (S §6.1: multipath). Slow: 31 s in Debug on a
// loaded 2-core machine (three LS-SVM hyper-parameter searches per model direction).
TEST(SongReproRuns, Table1LssvmBeatsPropagationModel) {
  ReproOptions options;
  options.seeds = {1};
  options.threads = 2;
  options.only = {"table1"};
  int progress_calls = 0;
  double last_fraction = 0.0;
  options.progress = [&](std::string_view, double fraction) {
    ++progress_calls;
    EXPECT_GE(fraction, last_fraction);
    last_fraction = fraction;
  };
  const auto report = reproduce_song(options);
  expect_valid(report);
  EXPECT_EQ(progress_calls, 3);
  EXPECT_DOUBLE_EQ(last_fraction, 1.0);
  const auto& t = table_named(report, "song_table1");
  ASSERT_EQ(t.rows.size(), 3U);
  EXPECT_EQ(text(t, 0, "situation"), "laboratory");
  EXPECT_EQ(text(t, 2, "situation"), "tunnel");
  EXPECT_DOUBLE_EQ(number(t, 2, "LS-SVM STD (published)"), 5.52);
  EXPECT_DOUBLE_EQ(number(t, 2, "propagation STD (published)"), 10.43);
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    for (std::size_t c = 1; c < t.columns.size(); ++c)
      EXPECT_TRUE(std::isfinite(std::get<double>(t.rows[r][c]))) << t.columns[c] << " row " << r;
    // A clear margin, not a tie: S's smallest ratio is 1.89 (tunnel); 1.5 leaves room for one
    // seed's 180 means.
    constexpr double kMinRatio = 1.5;
    EXPECT_GT(number(t, r, "propagation STD"), kMinRatio * number(t, r, "LS-SVM STD")) << r;
  }
  EXPECT_GT(number(t, 2, "propagation STD"), number(t, 0, "propagation STD"));
  EXPECT_GT(number(t, 2, "propagation STD"), number(t, 1, "propagation STD"));
  EXPECT_NO_THROW((void)table_named(report, "song_table1_second_session"));
}

// S Table 3 over seeds 1-3: structure, and the paper's ordering Fusion-EKF, FUKF < RFID-EKF,
// DR (seed 1 alone has Fusion-EKF only 5 % below DR; the three-seed mean is 0.64 x DR).
TEST(SongReproRuns, Table3Ordering) {
  ReproOptions options;
  options.seeds = {1, 2, 3};
  options.threads = 2;
  options.only = {"table3"};
  const auto report = reproduce_song(options);
  expect_valid(report);
  const auto& t = table_named(report, "song_table3");
  ASSERT_EQ(t.rows.size(), 5U);
  EXPECT_EQ(text(t, 0, "algorithm"), "RFID-EKF");
  EXPECT_DOUBLE_EQ(number(t, 1, "RMS (published)"), 2.03);
  EXPECT_DOUBLE_EQ(number(t, 2, "tags"), 16.0);
  EXPECT_DOUBLE_EQ(number(t, 1, "tags"), 42.0);
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    EXPECT_TRUE(std::isfinite(number(t, r, "RMS [m]"))) << r;
    EXPECT_TRUE(std::isfinite(number(t, r, "max [m]"))) << r;
    EXPECT_LE(number(t, r, "RMS min"), number(t, r, "RMS [m]")) << r;
    EXPECT_LE(number(t, r, "RMS [m]"), number(t, r, "RMS max")) << r;
  }
  // Output rates of S Table 3 (1 Hz RFID-EKF, 10 Hz otherwise), a 10 % band for the epochs
  // at the ends of the scored window.
  EXPECT_NEAR(number(t, 0, "rate [Hz]"), 1.0, 0.1);
  EXPECT_NEAR(number(t, 1, "rate [Hz]"), 10.0, 1.0);
  const double rfid = number(t, 0, "RMS [m]"), fusion = number(t, 1, "RMS [m]"),
               fukf = number(t, 2, "RMS [m]"), dr = number(t, 3, "RMS [m]");
  EXPECT_LT(fusion, dr);
  EXPECT_LT(fusion, rfid);
  EXPECT_LT(fukf, rfid);
  EXPECT_LT(fukf, dr);
}

// S Table 2 over seeds 1-5 with the plain reading of S eq. (38) beside our multi-lateration
// (docs/reproduction/song.md "Table 2: why"): the plain reading keeps wild fixes (mean max
// 29 m against our 8 m; S 20 m), is worse than ours (5.6 vs 3.5 m), and the RFID-EKF beats
// it (4.4 m) as S's did (ours it does not beat: 3.5 m).
TEST(SongReproRuns, Table2PlainEq38KeepsTheWildFixesTheEkfDamps) {
  ReproOptions options;
  options.seeds = {1, 2, 3, 4, 5};
  options.threads = 2;
  options.only = {"table2"};
  const auto report = reproduce_song(options);
  expect_valid(report);
  const auto& t = table_named(report, "song_table2");
  ASSERT_EQ(t.rows.size(), 3U);
  EXPECT_EQ(text(t, 1, "algorithm"), "multi-lateration");
  EXPECT_NE(text(t, 2, "algorithm").find("plain S eq. (38)"), std::string::npos);
  const double ekf = number(t, 0, "RMS [m]"), ours = number(t, 1, "RMS [m]"),
               plain = number(t, 2, "RMS [m]");
  // A wild fix is tens of metres: twice our maximum is a clear margin (measured 3.5 x).
  EXPECT_GT(number(t, 2, "max [m]"), 2.0 * number(t, 1, "max [m]"));
  EXPECT_GT(plain, ours);
  EXPECT_LT(ekf, plain);
}

// S Fig. 16 on seed 1: the filtered speed beats the raw wheel speed (S: "significantly
// improved"; ours 0.06 vs 0.11 m/s RMS), and the time line has all three curves.
TEST(SongReproRuns, Fig16FilteredSpeedBeatsRawWheel) {
  ReproOptions options;
  options.seeds = {1};
  options.only = {"fig16"};
  const auto report = reproduce_song(options);
  expect_valid(report);
  const auto& t = table_named(report, "song_fig16_speed");
  ASSERT_EQ(t.rows.size(), 3U);
  EXPECT_EQ(text(t, 0, "speed source"), "raw wheel speed");
  EXPECT_EQ(text(t, 1, "speed source"), "FUKF estimate");
  EXPECT_LT(number(t, 1, "RMS [m/s]"), number(t, 0, "RMS [m/s]"));
  ASSERT_EQ(report.figures.size(), 1U);
  ASSERT_EQ(report.figures[0].series.size(), 3U);
  for (const auto& series : report.figures[0].series) EXPECT_GT(series.x.size(), 100U);
}

}  // namespace
}  // namespace tagnav::repro
