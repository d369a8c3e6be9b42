// The tables, figure and files of `tagnav benchmark` (include/tagnav/repro/benchmark.hpp):
// report::write_experiment_outputs lays out README.md, tables/, figures/ and the interactive
// page, which is named benchmark.html here; benchmark.csv and benchmark_runs.csv hold every
// number for scripts.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

#include "benchmark_drive.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/repro/benchmark.hpp"

namespace tagnav::repro {
namespace {

namespace fs = std::filesystem;

std::string format(const char* pattern, double value) {
  if (!std::isfinite(value)) return "–";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

std::string range_text(const SeedSpread& s) {
  if (s.count == 0) return "–";
  return format("%.2f", s.min) + "–" + format("%.2f", s.max);
}

std::string worst_text(const BenchmarkCell& cell) {
  return std::to_string(cell.worst_seed) + (std::isfinite(cell.worst_rms_m)
                                                ? " (" + format("%.2f", cell.worst_rms_m) + ")"
                                                : " (no fix)");
}

std::string seeds_text(const std::vector<std::uint64_t>& seeds) {
  std::string text;
  for (std::size_t i = 0; i < seeds.size(); ++i) text += (i ? ", " : "") + std::to_string(seeds[i]);
  return text;
}

report::Figure rms_figure(const BenchmarkResult& result) {
  report::Figure figure;
  figure.id = "benchmark_rms";
  figure.title = "Horizontal RMS per preset and method (mean, min..max over seeds)";
  figure.y_label = "horizontal RMS error [m]";
  figure.log_y = true;
  std::string x_label = "preset (";
  std::vector<double> x;
  for (std::size_t p = 0; p < result.presets.size(); ++p) {
    x.push_back(static_cast<double>(p + 1));
    x_label += (p ? ", " : "") + std::to_string(p + 1) + " " + result.presets[p];
  }
  figure.x_label = x_label + ")";
  for (std::size_t m = 0; m < result.methods.size(); ++m) {
    report::Series series;
    series.name = result.methods[m];
    series.x = x;
    series.style = report::Series::Style::kPoints;
    for (std::size_t p = 0; p < result.presets.size(); ++p) {
      const BenchmarkCell& cell = result.cells[p * result.methods.size() + m];
      series.y.push_back(cell.rms_m.mean);
      // A band needs a value: without any fix the point is a gap and so is its band.
      series.y_low.push_back(cell.rms_m.count > 0 ? cell.rms_m.min : std::nan(""));
      series.y_high.push_back(cell.rms_m.count > 0 ? cell.rms_m.max : std::nan(""));
    }
    figure.series.push_back(std::move(series));
  }
  figure.caption =
      "Each point is the mean over seeds of one method's horizontal RMS error on one preset, "
      "scored while the vehicle is between the first and the last tag; the bar spans the "
      "seeds' min..max. Log scale: the methods span two orders of magnitude.";
  return figure;
}

report::Figure ratio_figure(const BenchmarkResult& result) {
  report::Figure figure = rms_figure(result);
  figure.id = "benchmark_rms_over_bound";
  figure.title = "Efficiency: horizontal RMS / PCRB per preset and method (mean, min..max)";
  figure.y_label = "RMS / bound (1 = the physical limit)";
  for (std::size_t m = 0; m < result.methods.size(); ++m) {
    report::Series& series = figure.series[m];
    for (std::size_t p = 0; p < result.presets.size(); ++p) {
      const SeedSpread& r = result.cells[p * result.methods.size() + m].rms_over_bound;
      series.y[p] = r.mean;
      series.y_low[p] = r.count > 0 ? r.min : std::nan("");
      series.y_high[p] = r.count > 0 ? r.max : std::nan("");
    }
  }
  figure.caption =
      "Each point is the mean over seeds of RMS / bound, the bound being the drive's own "
      "posterior Cramér-Rao bound (RMS of the filtering σ over the scored window). Log scale.";
  return figure;
}

void replace_file(const fs::path& from, const fs::path& to) {
  std::error_code error;
  fs::rename(from, to, error);
  if (error) throw Error(to.string(), 0, "", "cannot write: " + error.message());
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << text;
  file.flush();
  if (!file) throw Error(path.string(), 0, "", "cannot write");
}

std::string read_text(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  if (!file) throw Error(path.string(), 0, "", "cannot read back");
  return text.str();
}

// The user's configurations (--config), each in YAML flow style, so that a README says what
// was run.
std::string configs_text(const std::vector<MethodConfig>& configs) {
  if (configs.empty()) return "";
  std::string text =
      " Method configurations given with --config / --variant, merged over the protocol's:";
  for (std::size_t i = 0; i < configs.size(); ++i) {
    YAML::Emitter flow;
    flow.SetMapFormat(YAML::Flow);
    flow.SetSeqFormat(YAML::Flow);
    flow << parse_method_config(configs[i]);
    const std::string column = configs[i].label.empty()
                                   ? configs[i].method
                                   : configs[i].label + " (a variant of " + configs[i].method + ")";
    text += std::string(i == 0 ? " " : "; ") + column + " from " + configs[i].source + " `" +
            flow.c_str() + "`";
  }
  return text + ".";
}

}  // namespace

report::ExperimentReport benchmark_report(const BenchmarkResult& result) {
  report::ExperimentReport out;
  out.title = "tagnav benchmark";
  char wall[64];
  std::snprintf(wall, sizeof wall, "%.1f", result.wall_time_s);
  out.summary =
      "Every method on every preset, " + std::to_string(result.seeds.size()) + " seed" +
      (result.seeds.size() == 1 ? "" : "s") + " (" + seeds_text(result.seeds) + "), " +
      std::to_string(result.threads) + " thread" + (result.threads == 1 ? "" : "s") + ", " + wall +
      " s wall time.\n\n"
      "Protocol (the one `tagnav demo` follows; include/tagnav/repro/benchmark.hpp): each "
      "preset is simulated with each seed; " +
      (result.survey
           ? std::string("the site is surveyed (S §6.1's protocol in the preset's channel) and "
                         "every method but togashi ranges with the surveyed LS-SVM, its usable "
                         "reach and its σ(d); togashi keeps T eq. (1) on dBm data and takes the "
                         "surveyed model on S's 0-255 scale")
           : std::string("no site survey (--no-survey): every method ranges with its "
                         "built-in default model")) +
      "; no method gets an initial state (GNSS only where the preset has it: gnss_outage_dr); "
      "the estimates are scored while the vehicle centre is between the first and the last "
      "tag station (the whole drive on a preset without tags). RMS, p95 and lateral RMS are "
      "means over seeds; min–max and the worst seed show the spread." +
      configs_text(result.method_configs);

  out.messages = result.messages;
  report::Table table;
  table.id = "benchmark";
  table.title = "Accuracy per preset and method";
  table.columns = {"preset",           "method",    "RMS [m]",         "RMS min–max [m]",
                   "worst seed (RMS)", "p95 [m]",   "lateral RMS [m]", "lane rate",
                   "availability",     "bound [m]", "RMS/bound",       "95 % coverage",
                   "run time [ms]"};
  for (const BenchmarkCell& cell : result.cells) {
    table.rows.push_back({cell.preset, cell.method, cell.rms_m.mean, range_text(cell.rms_m),
                          worst_text(cell), cell.p95_m.mean, cell.lateral_rms_m.mean,
                          cell.lane_rate.mean, cell.availability.mean, cell.bound_m.mean,
                          cell.rms_over_bound.mean, cell.coverage_95.mean,
                          cell.run_time_s.mean * 1e3});
    if (cell.rms_m.missing > 0) {
      out.messages.push_back(cell.method + " on " + cell.preset + ": no fix at all in " +
                             std::to_string(cell.rms_m.missing) + " of " +
                             std::to_string(result.seeds.size()) + " seeds");
    }
    if (!cell.error.empty()) {
      out.messages.push_back(cell.method + " on " + cell.preset +
                             " refused the drive: " + cell.error);
    }
    if (cell.non_finite > 0) {
      out.messages.push_back(cell.method + " on " + cell.preset + ": " +
                             std::to_string(cell.non_finite) +
                             " estimates with a non-finite position (not scored)");
    }
  }
  table.caption =
      "Lane rate: share of scored epochs in the true lane (on a one-lane road: the share "
      "of estimates on the road). Availability: scored estimates over the epochs the "
      "method's output rate should give in the window. Bound: the drive's posterior "
      "Cramér-Rao bound (tagnav bound, docs/bound.md: the preset's own channel and sensors, "
      "the readings the drive decoded), RMS over the window of the filtering horizontal σ, mean "
      "over seeds; RMS/bound is the mean over seeds of each seed's ratio (1 = as good as any "
      "estimator could be). 95 % coverage: share of scored epochs whose truth lies inside "
      "the method's reported 95 % error ellipse, mean over seeds (0.95 = honest σ; below: "
      "overconfident; – : no covariance reported). Run time: the estimator's processing time per "
      "drive "
      "(machine-dependent; the drives are simulated once and not timed).";
  out.tables.push_back(std::move(table));

  report::Table presets;
  presets.id = "benchmark_presets";
  presets.title = "Presets";
  presets.columns = {"preset", "tags", "drive [s]", "scored from [s]", "scored to [s]"};
  for (std::size_t p = 0; p < result.presets.size(); ++p) {
    // The window of the first seed: the ground truth does not depend on the seed.
    const BenchmarkRun& run = result.runs[p * result.seeds.size() * result.methods.size()];
    presets.rows.push_back({result.presets[p], static_cast<double>(result.tags[p]),
                            result.drive_s[p], run.window.first, run.window.second});
  }
  presets.precision = 1;
  presets.caption =
      "scenarios/PRESET.yaml (docs/scenarios.md); the scored window is where the "
      "vehicle centre is between the first and the last tag station.";
  out.tables.push_back(std::move(presets));

  const bool any_gap =
      std::any_of(result.cells.begin(), result.cells.end(), [](const BenchmarkCell& c) {
        return c.gap_growth_m_per_100m.count > 0 || c.gap_worst_m_per_100m.count > 0;
      });
  if (any_gap) {
    report::Table gaps;
    gaps.id = "benchmark_gnss_gaps";
    gaps.title = "Dead reckoning through GNSS gaps";
    gaps.columns = {"preset",
                    "method",
                    "net growth [m/100 m]",
                    "net growth min–max",
                    "worst point [m/100 m]",
                    "worst point, max over seeds"};
    for (const BenchmarkCell& cell : result.cells) {
      if (cell.gap_growth_m_per_100m.count == 0 && cell.gap_worst_m_per_100m.count == 0) continue;
      gaps.rows.push_back({cell.preset, cell.method, cell.gap_growth_m_per_100m.mean,
                           range_text(cell.gap_growth_m_per_100m), cell.gap_worst_m_per_100m.mean,
                           cell.gap_worst_m_per_100m.max});
    }
    gaps.caption =
        "tagnav evaluate's GNSS-gap drift (eval/gnss_gaps.hpp: gaps of more than 5 s between "
        "fixes): net growth = (error at the first fix after the gap − error at the last fix "
        "before it) per 100 m driven, the largest over the drive's gaps; worst point = the "
        "largest (error − error at the gap's start) per 100 m at least 100 m into a gap. Means "
        "over seeds; issue 14's target: <= 1 m per 100 m.";
    out.tables.push_back(std::move(gaps));
  }

  out.figures.push_back(rms_figure(result));
  if (result.bound) out.figures.push_back(ratio_figure(result));
  return out;
}

report::Table benchmark_cells_table(const BenchmarkResult& result) {
  report::Table table;
  table.id = "benchmark_cells";
  table.title = "Accuracy per preset and method, every statistic";
  table.columns = {"preset", "method", "seeds", "seeds_without_fix"};
  const char* metrics[] = {
      "rms_m",      "p95_m",   "lateral_rms_m", "lane_rate",      "availability",
      "run_time_s", "bound_m", "bound_cross_m", "rms_over_bound", "lateral_over_bound"};
  for (const char* metric : metrics) {
    for (const char* stat : {"mean", "min", "max", "sd"}) {
      table.columns.push_back(std::string(metric) + "_" + stat);
    }
  }
  table.columns.insert(table.columns.end(), {"worst_seed", "worst_rms_m", "non_finite"});
  // Added after the first release of this file: appended so existing columns keep their place.
  for (const char* metric :
       {"nees_mean", "coverage_95", "gap_growth_m_per_100m", "gap_worst_m_per_100m"}) {
    for (const char* stat : {"mean", "min", "max", "sd"}) {
      table.columns.push_back(std::string(metric) + "_" + stat);
    }
  }
  table.precision = 6;
  for (const BenchmarkCell& cell : result.cells) {
    std::vector<report::Cell> row{cell.preset, cell.method,
                                  static_cast<double>(result.seeds.size()),
                                  static_cast<double>(cell.rms_m.missing)};
    for (const SeedSpread* s :
         {&cell.rms_m, &cell.p95_m, &cell.lateral_rms_m, &cell.lane_rate, &cell.availability,
          &cell.run_time_s, &cell.bound_m, &cell.bound_cross_m, &cell.rms_over_bound,
          &cell.lateral_over_bound}) {
      row.insert(row.end(), {s->mean, s->min, s->max, s->sd});
    }
    row.insert(row.end(), {static_cast<double>(cell.worst_seed), cell.worst_rms_m,
                           static_cast<double>(cell.non_finite)});
    for (const SeedSpread* s : {&cell.nees_mean, &cell.coverage_95, &cell.gap_growth_m_per_100m,
                                &cell.gap_worst_m_per_100m}) {
      row.insert(row.end(), {s->mean, s->min, s->max, s->sd});
    }
    table.rows.push_back(std::move(row));
  }
  return table;
}

report::Table benchmark_runs_table(const BenchmarkResult& result) {
  report::Table table;
  table.id = "benchmark_runs";
  table.title = "Every run";
  table.columns = {"preset", "method", "seed", "window_from_s", "window_to_s", "estimates",
                   "scored", "non_finite", "rms_m", "p95_m", "max_m", "lateral_rms_m", "lane_rate",
                   "availability", "run_time_s", "drive_s", "bound_m", "bound_cross_m",
                   "rms_over_bound", "lateral_over_bound", "error",
                   // appended after the first release: existing columns keep their place
                   "nees_mean", "coverage_95", "gap_growth_m_per_100m", "gap_worst_m_per_100m"};
  table.precision = 6;
  for (const BenchmarkRun& run : result.runs) {
    table.rows.push_back({run.preset,
                          run.method,
                          static_cast<double>(run.seed),
                          run.window.first,
                          run.window.second,
                          static_cast<double>(run.estimates),
                          static_cast<double>(run.scored),
                          static_cast<double>(run.non_finite),
                          run.rms_m,
                          run.p95_m,
                          run.max_m,
                          run.lateral_rms_m,
                          run.lane_rate,
                          run.availability,
                          run.run_time_s,
                          run.drive_s,
                          run.bound_m,
                          run.bound_cross_m,
                          run.rms_over_bound,
                          run.lateral_over_bound,
                          run.error,
                          run.nees_mean,
                          run.coverage_95,
                          run.gap_growth_m_per_100m,
                          run.gap_worst_m_per_100m});
  }
  return table;
}

namespace detail {

void write_text_file(const fs::path& path, const std::string& text) { write_text(path, text); }

std::vector<fs::path> write_outputs_as(const report::ExperimentReport& report, const fs::path& dir,
                                       const std::string& html_name,
                                       std::vector<std::string>* messages) {
  const report::ExperimentOutputs written = report::write_experiment_outputs(report, dir);
  if (messages != nullptr) *messages = written.messages;
  std::vector<fs::path> files;
  for (const auto& file : written.files) {
    if (file.filename() != "report.html") files.push_back(file);
  }
  replace_file(dir / "report.html", dir / html_name);
  files.push_back(dir / html_name);
  std::string readme = read_text(dir / "README.md");
  const std::string link = "[report.html](report.html)";
  const auto at = readme.find(link);
  const std::string own = "[" + html_name + "](" + html_name + ")";
  if (at != std::string::npos) {
    readme.replace(at, link.size(), own);
  } else {
    readme += "\nEvery table and figure, interactive: " + own + ".\n";
  }
  write_text(dir / "README.md", readme);
  return files;
}

}  // namespace detail

BenchmarkOutputs write_benchmark_outputs(const BenchmarkResult& result,
                                         const std::filesystem::path& dir) {
  const report::ExperimentReport report = benchmark_report(result);
  const report::Table cells = benchmark_cells_table(result);
  const report::Table runs = benchmark_runs_table(result);
  report::validate(cells);
  report::validate(runs);
  BenchmarkOutputs outputs;
  // The interactive page is benchmark.html, beside benchmark.csv; README.md links to it.
  outputs.files = detail::write_outputs_as(report, dir, "benchmark.html", &outputs.messages);
  std::string readme = read_text(dir / "README.md");
  readme +=
      "\nEvery statistic per preset and method: [benchmark.csv](benchmark.csv); every "
      "run (preset x method x seed): [benchmark_runs.csv](benchmark_runs.csv).\n";
  write_text(dir / "README.md", readme);
  for (const auto& [table, name] :
       {std::pair{&cells, "benchmark.csv"}, std::pair{&runs, "benchmark_runs.csv"}}) {
    std::ostringstream csv;
    report::write_table_csv(*table, csv);
    write_text(dir / name, csv.str());
    outputs.files.push_back(dir / name);
  }
  return outputs;
}

}  // namespace tagnav::repro
