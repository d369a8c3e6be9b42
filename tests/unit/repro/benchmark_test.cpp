// tagnav benchmark (repro/benchmark.hpp): a small run (1 preset x 2 methods x 1 seed) writes
// its files with one row per preset x method, the scores obey their invariants, the numbers do
// not depend on the thread count, every preset of the default set exists, and bad options
// name their field.
#include "tagnav/repro/benchmark.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/repro/site_survey.hpp"

namespace tagnav::repro {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t count_lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

BenchmarkOptions small_options(unsigned threads) {
  BenchmarkOptions options;
  options.presets = {"togashi_main_2"};  // the shortest paper drive (~8 s)
  options.methods = {"togashi", "rfid-ekf"};
  options.seeds = {1};
  options.threads = threads;
  return options;
}

TEST(Benchmark, SmallRunWritesOneRowPerPresetAndMethod) {
  // GIVEN one preset, two methods and one seed
  const BenchmarkOptions options = small_options(2);
  std::size_t progress_calls = 0;
  double last_fraction = 0.0;
  BenchmarkOptions with_progress = options;
  with_progress.progress = [&](std::string_view, double fraction) {
    ++progress_calls;
    EXPECT_GE(fraction, last_fraction);  // calls are serialised and monotone
    last_fraction = fraction;
  };
  // WHEN the benchmark runs
  const BenchmarkResult result = run_benchmark(with_progress);
  // THEN there is one cell per preset x method and one run per preset x method x seed
  ASSERT_EQ(result.cells.size(), 2U);
  ASSERT_EQ(result.runs.size(), 2U);
  EXPECT_EQ(progress_calls, 1U + 2U);  // one drive, two method runs
  EXPECT_DOUBLE_EQ(last_fraction, 1.0);
  ASSERT_EQ(result.tags.size(), 1U);
  EXPECT_GT(result.tags.front(), 0U);
  for (const BenchmarkRun& run : result.runs) {
    // and every score obeys its invariants
    EXPECT_GT(run.scored, 0U) << run.method;
    EXPECT_LE(run.scored, run.estimates) << run.method;
    EXPECT_TRUE(std::isfinite(run.rms_m)) << run.method;
    EXPECT_GE(run.rms_m, 0.0) << run.method;
    EXPECT_GE(run.p95_m, 0.0) << run.method;
    EXPECT_LE(run.p95_m, run.max_m) << run.method;
    EXPECT_LE(run.rms_m, run.max_m) << run.method;
    EXPECT_GE(run.availability, 0.0) << run.method;
    EXPECT_LE(run.availability, 1.0) << run.method;
    EXPECT_GE(run.lane_rate, 0.0) << run.method;
    EXPECT_LE(run.lane_rate, 1.0) << run.method;
    EXPECT_GE(run.run_time_s, 0.0) << run.method;
    EXPECT_EQ(run.non_finite, 0U) << run.method;
    EXPECT_LT(run.window.first, run.window.second) << run.method;
    // and the drive's bound is there, positive, and the ratios are the ratios
    EXPECT_TRUE(std::isfinite(run.bound_m)) << run.method;
    EXPECT_GT(run.bound_m, 0.0) << run.method;
    EXPECT_GT(run.bound_cross_m, 0.0) << run.method;
    EXPECT_LE(run.bound_cross_m, run.bound_m) << run.method;  // one axis of the horizontal σ
    EXPECT_DOUBLE_EQ(run.rms_over_bound, run.rms_m / run.bound_m) << run.method;
    EXPECT_DOUBLE_EQ(run.lateral_over_bound, run.lateral_rms_m / run.bound_cross_m);
    // and the consistency of the reported σ: a share and a positive mean NEES, present for
    // the EKF (which reports its covariance)
    if (run.method == "rfid-ekf") {
      EXPECT_TRUE(std::isfinite(run.coverage_95));
    }
    if (std::isfinite(run.coverage_95)) {
      EXPECT_GE(run.coverage_95, 0.0) << run.method;
      EXPECT_LE(run.coverage_95, 1.0) << run.method;
      EXPECT_GT(run.nees_mean, 0.0) << run.method;
    }
  }
  // The bound is the drive's, not the method's.
  EXPECT_EQ(result.runs[0].bound_m, result.runs[1].bound_m);
  for (const BenchmarkCell& cell : result.cells) {
    EXPECT_EQ(cell.rms_m.count, 1U);
    EXPECT_EQ(cell.rms_m.missing, 0U);
    EXPECT_EQ(cell.worst_seed, 1U);
    EXPECT_DOUBLE_EQ(cell.worst_rms_m, cell.rms_m.mean);
  }

  // WHEN the outputs are written
  const fs::path dir = fs::temp_directory_path() / ("tagnav_benchmark_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const BenchmarkOutputs outputs = write_benchmark_outputs(result, dir);
  // THEN README.md has a Markdown row per preset x method and links the page and the CSVs
  const std::string readme = slurp(dir / "README.md");
  EXPECT_EQ(count_of(readme, "| togashi_main_2 | togashi |"), 1U) << readme;
  EXPECT_EQ(count_of(readme, "| togashi_main_2 | rfid-ekf |"), 1U) << readme;
  EXPECT_NE(readme.find("[benchmark.html](benchmark.html)"), std::string::npos);
  EXPECT_NE(readme.find("[benchmark.csv](benchmark.csv)"), std::string::npos);
  EXPECT_EQ(readme.find("report.html"), std::string::npos);
  EXPECT_NE(readme.find("RMS/bound"), std::string::npos);
  // and the CSVs have a header and one row per cell / run
  EXPECT_EQ(count_lines(slurp(dir / "benchmark.csv")), 1U + 2U);
  EXPECT_EQ(count_lines(slurp(dir / "benchmark_runs.csv")), 1U + 2U);
  EXPECT_EQ(slurp(dir / "benchmark.csv").rfind("preset,method,seeds", 0), 0U);
  // the consistency columns come last, so the older columns keep their place
  const std::string runs_csv = slurp(dir / "benchmark_runs.csv");
  EXPECT_NE(
      runs_csv.find(",error,nees_mean,coverage_95,gap_growth_m_per_100m,gap_worst_m_per_100m\n"),
      std::string::npos);
  EXPECT_NE(slurp(dir / "benchmark.csv").find(",non_finite,nees_mean_mean,"), std::string::npos);
  EXPECT_NE(readme.find("95 % coverage"), std::string::npos);
  // a drive without GNSS has no gap to score: NaN, and no GNSS-gap table
  for (const BenchmarkRun& run : result.runs) EXPECT_TRUE(std::isnan(run.gap_growth_m_per_100m));
  EXPECT_EQ(readme.find("Dead reckoning through GNSS gaps"), std::string::npos);
  // and the page is one self-contained file named benchmark.html
  EXPECT_TRUE(fs::exists(dir / "benchmark.html"));
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  EXPECT_NE(slurp(dir / "benchmark.html").find("rfid-ekf"), std::string::npos);
  for (const auto& file : outputs.files) EXPECT_TRUE(fs::exists(file)) << file;
  fs::remove_all(dir);

  // AND one thread gives the same numbers (only run times differ)
  const BenchmarkResult serial = run_benchmark(small_options(1));
  ASSERT_EQ(serial.runs.size(), result.runs.size());
  for (std::size_t i = 0; i < serial.runs.size(); ++i) {
    EXPECT_EQ(serial.runs[i].method, result.runs[i].method);
    EXPECT_EQ(serial.runs[i].estimates, result.runs[i].estimates);
    EXPECT_EQ(serial.runs[i].rms_m, result.runs[i].rms_m);
    EXPECT_EQ(serial.runs[i].lateral_rms_m, result.runs[i].lateral_rms_m);
  }
}

TEST(Benchmark, GnssGapDriftOfTheDeadReckoningPreset) {
  // GIVEN gnss_outage_dr (GNSS, then 600 m without GNSS or tags) and fusion-ekf, which uses
  // GNSS, without survey and bound (neither is needed for the drift)
  BenchmarkOptions options;
  options.presets = {"gnss_outage_dr"};
  options.methods = {"fusion-ekf"};
  options.seeds = {1};
  options.survey = false;
  options.bound = false;
  const BenchmarkResult result = run_benchmark(options);
  ASSERT_EQ(result.runs.size(), 1U);
  const BenchmarkRun& run = result.runs.front();
  // THEN the gap is scored: a finite net growth, and the worst point at or above it (the
  // worst point is the largest growth rate at least 100 m into the gap, the end among them)
  ASSERT_TRUE(std::isfinite(run.gap_growth_m_per_100m)) << run.error;
  ASSERT_TRUE(std::isfinite(run.gap_worst_m_per_100m));
  EXPECT_GE(run.gap_worst_m_per_100m, run.gap_growth_m_per_100m - 1e-12);
  EXPECT_EQ(result.cells.front().gap_growth_m_per_100m.count, 1U);
  // and the report has the GNSS-gap table with the preset's row
  const report::ExperimentReport report = benchmark_report(result);
  const auto gaps =
      std::find_if(report.tables.begin(), report.tables.end(),
                   [](const report::Table& t) { return t.id == "benchmark_gnss_gaps"; });
  ASSERT_NE(gaps, report.tables.end());
  EXPECT_EQ(gaps->rows.size(), 1U);
}

TEST(Benchmark, SeedSpreadSkipsMissingValues) {
  const SeedSpread s = seed_spread({1.0, std::nan(""), 3.0, 2.0});
  EXPECT_EQ(s.count, 3U);
  EXPECT_EQ(s.missing, 1U);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 3.0);
  EXPECT_DOUBLE_EQ(s.sd, 1.0);  // sample sd of {1, 2, 3}
  const SeedSpread none = seed_spread({std::nan("")});
  EXPECT_EQ(none.count, 0U);
  EXPECT_TRUE(std::isnan(none.mean));
  EXPECT_DOUBLE_EQ(seed_spread({4.0}).sd, 0.0);
}

TEST(Benchmark, DefaultPresetsExistAndParse) {
  const auto known = preset_names();
  const auto defaults = default_benchmark_presets();
  EXPECT_GE(defaults.size(), 10U);
  for (const auto& name : defaults) {
    EXPECT_NE(std::find(known.begin(), known.end(), name), known.end()) << name;
    EXPECT_NO_THROW((void)preset_scenario(name)) << name;
  }
}

TEST(Benchmark, ProtocolConfigFollowsTheDemo) {
  SiteSurvey survey;
  survey.usable_range_m = 12.0;
  EXPECT_EQ(protocol_method_config("togashi", &survey).size(), 0U);
  EXPECT_EQ(protocol_method_config("rfid-ekf", nullptr).size(), 0U);
  const YAML::Node config = protocol_method_config("fukf", &survey);
  EXPECT_DOUBLE_EQ(config["ranging"]["max_range_m"].as<double>(), 12.0);
  EXPECT_TRUE(config["ranging"]["sigma_from_model"].as<bool>());
  // togashi keeps T eq. (1) on dBm data; S's 0-255 scale needs the surveyed model
  EXPECT_FALSE(protocol_uses_survey("togashi", io::RssiUnit::kDbm));
  EXPECT_TRUE(protocol_uses_survey("togashi", io::RssiUnit::kNormalised255));
  EXPECT_TRUE(protocol_uses_survey("fusion-ekf", io::RssiUnit::kDbm));
  // tight: the Song methods' ranging options until the survey carries tight's own law, then
  // that law's config block (and tight's own range limit)
  EXPECT_DOUBLE_EQ(protocol_method_config("tight", &survey)["ranging"]["max_range_m"].as<double>(),
                   12.0);
  survey.tight_law.emplace();
  survey.tight_law->distance.r1 = -72.5;
  survey.tight_law->distance.exponent = 1.9;
  survey.tight_law->distance_residuals.mad_sigma = 3.5;
  const YAML::Node tight = protocol_method_config("tight", &survey);
  EXPECT_DOUBLE_EQ(tight["ranging"]["r1"].as<double>(), -72.5);
  EXPECT_DOUBLE_EQ(tight["ranging"]["exponent"].as<double>(), 1.9);
  EXPECT_DOUBLE_EQ(tight["rssi_sigma"].as<double>(), 3.5);
  EXPECT_FALSE(tight["ranging"]["max_range_m"]);
}

TEST(Benchmark, UserConfigMergesOverTheProtocolKeyByKey) {
  SiteSurvey survey;
  survey.usable_range_m = 12.0;
  const YAML::Node protocol = protocol_method_config("fukf", &survey);
  const YAML::Node merged = merge_method_config(
      protocol, YAML::Load("{ranging: {max_range_m: 9}, shared_scale_ranges: true, "
                           "beta_few_tags: [0.5, 0.5]}"));
  // a key of the user's wins, the map it sits in keeps the protocol's other keys
  EXPECT_DOUBLE_EQ(merged["ranging"]["max_range_m"].as<double>(), 9.0);
  EXPECT_TRUE(merged["ranging"]["sigma_from_model"].as<bool>());
  EXPECT_TRUE(merged["shared_scale_ranges"].as<bool>());
  EXPECT_EQ(merged["beta_few_tags"].size(), 2U);
  // and the protocol's own node is left as it was
  EXPECT_DOUBLE_EQ(protocol["ranging"]["max_range_m"].as<double>(), 12.0);
  EXPECT_FALSE(protocol["shared_scale_ranges"]);
  // a scalar over a map replaces it whole (the method's reader then says what it expects)
  EXPECT_TRUE(merge_method_config(protocol, YAML::Load("{ranging: 3}"))["ranging"].IsScalar());
  // an empty text is an empty map; a sequence or broken YAML names the file and line
  EXPECT_EQ(parse_method_config({"fukf", "empty.yaml", "", ""}).size(), 0U);
  try {
    (void)parse_method_config({"fukf", "list.yaml", "\n[1, 2]", ""});
    ADD_FAILURE() << "a sequence was taken as a configuration";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, "list.yaml");
  }
  EXPECT_THROW((void)parse_method_config({"fukf", "bad.yaml", "a: [1, 2", ""}), Error);
}

TEST(Benchmark, UserConfigReachesTheRunsAndIsRecorded) {
  // GIVEN rfid-ekf configured to output at 5 Hz instead of its default 1 Hz (S Table 3)
  BenchmarkOptions options = small_options(1);
  const BenchmarkResult plain = run_benchmark(options);
  options.method_configs = {{"rfid-ekf", "five_hz.yaml", "output_rate_hz: 5", ""}};
  const BenchmarkResult configured = run_benchmark(options);
  // THEN its runs give about five times the estimates, togashi's are untouched
  ASSERT_EQ(plain.runs.size(), 2U);
  ASSERT_EQ(configured.runs.size(), 2U);
  EXPECT_EQ(configured.runs[0].estimates, plain.runs[0].estimates);  // togashi
  EXPECT_GT(configured.runs[1].estimates, 4 * plain.runs[1].estimates);
  // AND the README says which configuration ran
  const std::string summary = benchmark_report(configured).summary;
  EXPECT_NE(summary.find("rfid-ekf from five_hz.yaml `{output_rate_hz: 5}`"), std::string::npos)
      << summary;
  EXPECT_EQ(benchmark_report(plain).summary.find("--config"), std::string::npos);
  // AND a mistyped option is refused once, before the runs, naming the file
  options.method_configs = {{"rfid-ekf", "typo.yaml", "output_rate: 5", ""}};
  try {
    (void)run_benchmark(options);
    ADD_FAILURE() << "a mistyped option ran";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, "typo.yaml");
    EXPECT_NE(std::string(e.what()).find("output_rate"), std::string::npos) << e.what();
  }
}

TEST(Benchmark, AVariantIsAnExtraColumnOnTheSameDrives) {
  // GIVEN rfid-ekf and a variant of it at 5 Hz
  BenchmarkOptions options = small_options(1);
  options.methods = {"rfid-ekf"};
  options.method_configs = {{"rfid-ekf", "five_hz.yaml", "output_rate_hz: 5", "rfid-ekf-5hz"}};
  const BenchmarkResult result = run_benchmark(options);
  // THEN the variant is a column of its own after the methods, on the same drive
  ASSERT_EQ(result.methods, (std::vector<std::string>{"rfid-ekf", "rfid-ekf-5hz"}));
  ASSERT_EQ(result.runs.size(), 2U);
  EXPECT_EQ(result.runs[1].method, "rfid-ekf-5hz");
  EXPECT_EQ(result.runs[1].drive_s, result.runs[0].drive_s);
  EXPECT_GT(result.runs[1].estimates, 4 * result.runs[0].estimates);
  ASSERT_EQ(result.cells.size(), 2U);
  EXPECT_EQ(result.cells[1].method, "rfid-ekf-5hz");
  EXPECT_NE(benchmark_report(result).summary.find("rfid-ekf-5hz (a variant of rfid-ekf)"),
            std::string::npos);
  // AND a variant's label must not be a method's name or repeated, its method must exist
  auto field_of = [&](std::vector<MethodConfig> configs) {
    BenchmarkOptions bad = small_options(1);
    bad.method_configs = std::move(configs);
    try {
      bad.validate();
    } catch (const Error& e) {
      return e.where().field;
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(field_of({{"rfid-ekf", "a.yaml", "", "togashi"}}), "variant");
  EXPECT_EQ(field_of({{"rfid-ekf", "a.yaml", "", "v"}, {"togashi", "b.yaml", "", "v"}}), "variant");
  EXPECT_EQ(field_of({{"kalman-magic", "a.yaml", "", "v"}}), "variant");
  EXPECT_EQ(field_of({{"fukf", "a.yaml", "", "v"}}), "(no error)");  // not in the run: fine
}

TEST(Benchmark, BadOptionsNameTheirField) {
  auto field_of = [](const BenchmarkOptions& options) {
    try {
      options.validate();
    } catch (const Error& e) {
      return e.where().field;
    }
    return std::string("(no error)");
  };
  BenchmarkOptions options = small_options(1);
  options.seeds = {};
  EXPECT_EQ(field_of(options), "seeds");
  options.seeds = {2, 2};
  EXPECT_EQ(field_of(options), "seeds");
  options = small_options(0);
  EXPECT_EQ(field_of(options), "threads");
  options = small_options(1);
  options.methods = {"togashi", "kalman-magic"};
  EXPECT_EQ(field_of(options), "methods");
  options = small_options(1);
  options.presets = {"no_such_road"};
  EXPECT_EQ(field_of(options), "presets");
  options = small_options(1);
  options.presets = {"default", "default"};
  EXPECT_EQ(field_of(options), "presets");
  options = small_options(1);
  options.method_configs = {{"fukf", "f.yaml", "", ""}};  // fukf is not in this run
  EXPECT_EQ(field_of(options), "config");
  options.method_configs = {{"togashi", "a.yaml", "", ""}, {"togashi", "b.yaml", "", ""}};
  EXPECT_EQ(field_of(options), "config");
}

}  // namespace
}  // namespace tagnav::repro
