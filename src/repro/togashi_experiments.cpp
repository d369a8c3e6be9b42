// `reproduce togashi`: which drives and runs each T experiment needs, running them in
// parallel (each drive simulated once per seed), and the report's figures and tables.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/togashi.hpp"
#include "tagnav/ranging/path_loss_model.hpp"
#include "tagnav/repro/experiment.hpp"
#include "tagnav/repro/parallel.hpp"
#include "tagnav/repro/togashi_runs.hpp"
#include "tagnav/sim/profiles.hpp"

namespace tagnav::repro {
namespace {

using report::Cell;
using report::Figure;
using report::Series;
using report::Table;
using togashi::Course;
using togashi::Drive;
using togashi::DriveResult;
using togashi::RunConfig;
using togashi::RunResult;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// T Table IV placement intervals; Fig. 5 shows 0.25-5 m (10 m has too few fixes to plot).
const std::vector<double> kAllSpacings{0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0};
const std::vector<double> kTimelineSpacings{0.25, 0.5, 1.0, 2.0, 5.0};
// Fig. 10: T's B values are not stated; 40 m = the communication range (T Table IV). With
// the free-space eq. (1) and the -102 dBm sensitivity no RSSI maps beyond 40 m, so B = 40 m
// is the same as no cut-off.
const std::vector<double> kCutoffSpacings{0.25, 0.5, 1.0, 2.0};
const std::vector<double> kCutoffs{10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0};
constexpr double kNoCutoffB = 40.0;
constexpr RunConfig kEight{8, 0.0};
constexpr RunConfig kFour{4, 0.0};
// Fig. 7 bins of the received-signal count.
constexpr int kSignalBin = 5;

// A figure's frame: id, title and axes (series are added by each experiment).
Figure make_figure(std::string id, std::string title, std::string x_label, std::string y_label,
                   bool log_x) {
  Figure figure;
  figure.id = std::move(id);
  figure.title = std::move(title);
  figure.x_label = std::move(x_label);
  figure.y_label = std::move(y_label);
  figure.log_x = log_x;
  return figure;
}

const std::vector<ExperimentInfo>& experiments() {
  static const std::vector<ExperimentInfo> list{
      {"fig5", "T Fig. 5: error time line, 4 antennas, spacings 0.25-5 m, both courses"},
      {"fig6", "T Fig. 6: error and fix availability vs tag spacing 0.25-20 m, 8 antennas"},
      {"fig7", "T Fig. 7: error vs number of received signals, 8 antennas, backstreet"},
      {"fig8", "T Fig. 8: received signals vs tag spacing, 8 antennas, backstreet"},
      {"fig9", "T Fig. 9: 4 vs 8 antennas, backstreet"},
      {"fig10", "T Fig. 10: distance cut-off B, 8 antennas, backstreet"},
      {"table5", "T Table V: RSSI -> distance by eq. (1) at +-0 and +1 dB"},
  };
  return list;
}

// The estimator's reception window (every run uses the default), for captions and columns.
double reception_window_s() { return estimators::TogashiOptions{}.reception_window_s; }
std::string reception_window_text() {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", reception_window_s());
  return text;
}

std::string number(double value, int decimals = 2) {
  if (!std::isfinite(value)) return "–";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string spacing_label(double spacing_m) {
  char text[32];
  std::snprintf(text, sizeof text, "%g m", spacing_m);
  return text;
}

std::string course_title(Course course) {
  return course == Course::kMain ? "main street" : "backstreet";
}

/// Mean and min..max of the finite values (NaN when there is none).
struct Spread {
  double mean = kNaN, low = kNaN, high = kNaN;
  std::size_t count = 0;
};

Spread spread_of(const std::vector<double>& values) {
  Spread s;
  double sum = 0.0;
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    s.low = s.count == 0 ? v : std::min(s.low, v);
    s.high = s.count == 0 ? v : std::max(s.high, v);
    ++s.count;
  }
  if (s.count > 0) s.mean = sum / static_cast<double>(s.count);
  return s;
}

void push(Series& series, double x, const Spread& s) {
  series.x.push_back(x);
  series.y.push_back(s.mean);
  series.y_low.push_back(s.low);
  series.y_high.push_back(s.high);
}

Series published_series(std::string name, std::vector<double> x, std::vector<double> y) {
  Series s;
  s.name = std::move(name);
  s.x = std::move(x);
  s.y = std::move(y);
  s.style = Series::Style::kPoints;
  s.published = true;
  return s;
}

double percentile_of(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);  // numpy's default
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (position - static_cast<double>(below)) * (values[above] - values[below]);
}

// --- The plan: drives, the configs run on each, and the results ---------------------------------

class Plan {
 public:
  void need(Course course, double spacing_m, RunConfig config, const std::string& experiment,
            bool noise_free = false) {
    const Drive drive{course, spacing_m, noise_free};
    auto it = std::find(drives_.begin(), drives_.end(), drive);
    if (it == drives_.end()) {
      drives_.push_back(drive);
      configs_.emplace_back();
      labels_.push_back(experiment);
      it = drives_.end() - 1;
    }
    auto& configs = configs_[static_cast<std::size_t>(it - drives_.begin())];
    if (std::find(configs.begin(), configs.end(), config) == configs.end())
      configs.push_back(config);
  }

  void run(const ReproOptions& options) {
    seeds_ = options.seeds;
    const std::size_t jobs = drives_.size() * seeds_.size();
    results_.assign(jobs, DriveResult{});
    std::mutex progress_mutex;
    std::size_t done = 0;
    parallel_for(jobs, options.threads, [&](std::size_t job) {
      const std::size_t d = job / seeds_.size();
      const std::size_t s = job % seeds_.size();
      results_[job] = togashi::run_drive(drives_[d], seeds_[s], configs_[d]);
      if (options.progress) {
        const std::lock_guard lock(progress_mutex);
        ++done;
        options.progress(labels_[d], static_cast<double>(done) / static_cast<double>(jobs));
      }
    });
  }

  [[nodiscard]] std::size_t seed_count() const { return seeds_.size(); }
  [[nodiscard]] std::size_t drive_count() const { return drives_.size(); }
  [[nodiscard]] std::size_t run_count() const {
    std::size_t runs = 0;
    for (const auto& configs : configs_) runs += configs.size();
    return runs * seeds_.size();
  }
  [[nodiscard]] const std::vector<DriveResult>& results() const { return results_; }

  [[nodiscard]] const DriveResult& drive(Course course, double spacing_m, std::size_t seed) const {
    return results_[index(course, spacing_m, false) * seeds_.size() + seed];
  }
  [[nodiscard]] const RunResult& run(Course course, double spacing_m, std::size_t seed,
                                     RunConfig config, bool noise_free = false) const {
    const std::size_t d = index(course, spacing_m, noise_free);
    const auto& configs = configs_[d];
    const auto it = std::find(configs.begin(), configs.end(), config);
    if (it == configs.end()) throw InternalError("reproduce togashi: config was not planned");
    return results_[d * seeds_.size() + seed].runs[static_cast<std::size_t>(it - configs.begin())];
  }
  /// Per seed: the run's mean error (NaN without a scored epoch).
  [[nodiscard]] std::vector<double> mean_errors(Course course, double spacing_m, RunConfig config,
                                                bool noise_free = false) const {
    std::vector<double> values;
    for (std::size_t s = 0; s < seeds_.size(); ++s) {
      const RunResult& r = run(course, spacing_m, s, config, noise_free);
      values.push_back(r.scored > 0 ? r.mean_error_m : kNaN);
    }
    return values;
  }
  [[nodiscard]] std::vector<double> availability(Course course, double spacing_m,
                                                 RunConfig config) const {
    std::vector<double> values;
    for (std::size_t s = 0; s < seeds_.size(); ++s) {
      const RunResult& r = run(course, spacing_m, s, config);
      values.push_back(r.epochs > 0
                           ? 100.0 * static_cast<double>(r.fixes) / static_cast<double>(r.epochs)
                           : 0.0);
    }
    return values;
  }

 private:
  [[nodiscard]] std::size_t index(Course course, double spacing_m, bool noise_free) const {
    const auto it = std::find(drives_.begin(), drives_.end(), Drive{course, spacing_m, noise_free});
    if (it == drives_.end()) throw InternalError("reproduce togashi: drive was not planned");
    return static_cast<std::size_t>(it - drives_.begin());
  }

  std::vector<Drive> drives_;
  std::vector<std::vector<RunConfig>> configs_;
  std::vector<std::string> labels_;
  std::vector<std::uint64_t> seeds_;
  std::vector<DriveResult> results_;
};

const std::vector<Course> kCourses{Course::kMain, Course::kBack};

void plan_experiment(Plan& plan, const std::string& id) {
  if (id == "fig5") {
    for (const Course c : kCourses)
      for (const double s : kTimelineSpacings) plan.need(c, s, kFour, id);
  } else if (id == "fig6") {
    for (const Course c : kCourses) {
      for (const double s : kAllSpacings) {
        plan.need(c, s, kEight, id);
        plan.need(c, s, kEight, id, true);  // the method's own error floor
      }
    }
  } else if (id == "fig7" || id == "fig8") {
    for (const double s : kAllSpacings) plan.need(Course::kBack, s, kEight, id);
  } else if (id == "fig9") {
    for (const double s : kTimelineSpacings) {
      plan.need(Course::kBack, s, kFour, id);
      plan.need(Course::kBack, s, kEight, id);
    }
  } else if (id == "fig10") {
    for (const double s : kCutoffSpacings) {
      plan.need(Course::kBack, s, kEight, id);
      for (const double b : kCutoffs)
        if (b != kNoCutoffB) plan.need(Course::kBack, s, RunConfig{8, b}, id);
    }
  }
}

// --- Figures and tables -------------------------------------------------------------------------

void fig5(const Plan& plan, report::ExperimentReport& out) {
  Figure figure =
      make_figure("togashi_fig5_timeline", "T Fig. 5: error time line, 4 antennas",
                  "time since start of drive [s]", "horizontal error [m]", /*log_x=*/false);
  Table table;
  table.id = "togashi_fig5";
  table.title = "T Fig. 5: mean error per course and spacing, 4 antennas";
  table.columns = {"course",  "spacing [m]",    "mean error [m]", "min [m]",
                   "max [m]", "fixes / epochs", "published"};
  for (const Course course : kCourses) {
    for (const double spacing : kTimelineSpacings) {
      // Epoch times are the same for every seed (the trajectory and sensor clock are).
      std::map<long long, std::vector<double>> errors;
      std::size_t fixes = 0;
      std::size_t epochs = 0;
      for (std::size_t s = 0; s < plan.seed_count(); ++s) {
        const RunResult& run = plan.run(course, spacing, s, kFour);
        fixes += run.fixes;
        epochs += run.epochs;
        for (const togashi::EpochResult& e : run.timeline) {
          auto& at = errors[std::llround(e.t * 1e3)];
          at.push_back(e.fix ? e.error_m : kNaN);
        }
      }
      Series series;
      series.name = course_title(course) + ", " + spacing_label(spacing);
      for (const auto& [t_ms, values] : errors)
        push(series, static_cast<double>(t_ms) * 1e-3, spread_of(values));
      figure.series.push_back(std::move(series));
      const Spread mean = spread_of(plan.mean_errors(course, spacing, kFour));
      table.rows.push_back({course_title(course), spacing, mean.mean, mean.low, mean.high,
                            std::to_string(fixes) + " / " + std::to_string(epochs),
                            std::string("no number in the text")});
    }
  }
  figure.caption =
      "Mean over seeds of each epoch's horizontal error of C''(t_n) (bars: min..max over "
      "seeds; gaps: no seed had a fix), first and last values included as T Fig. 5 shows "
      "them. 4 antennas = the corner antennas of the same 8-antenna drives. T gives no "
      "numbers for Fig. 5 in the text (\"mostly similar for both road shapes and all the "
      "placement intervals\"), so no published series is drawn.";
  table.caption =
      "Mean error excluding the first and last estimate of each run (T §IV-A), mean and "
      "min..max of the per-seed means.";
  out.figures.push_back(std::move(figure));
  out.tables.push_back(std::move(table));
}

void fig6(const Plan& plan, report::ExperimentReport& out) {
  Figure error =
      make_figure("togashi_fig6_error_vs_spacing", "T Fig. 6: error vs tag spacing, 8 antennas",
                  "tag spacing [m]", "mean horizontal error [m]", /*log_x=*/true);
  Figure availability = make_figure("togashi_fig6_availability",
                                    "T Fig. 6 (text): fix availability vs tag spacing, 8 antennas",
                                    "tag spacing [m]", "epochs with a fix [%]", /*log_x=*/true);
  Table table;
  table.id = "togashi_fig6";
  table.title = "T Fig. 6: error and fix availability vs tag spacing, 8 antennas";
  table.columns = {"spacing [m]",         "main: error [m]", "main: min..max",
                   "back: error [m]",     "back: min..max",  "main noise-free [m]",
                   "back noise-free [m]", "main: fixes [%]", "back: fixes [%]",
                   "published error [m]", "published fixes"};
  for (const Course course : kCourses) {
    Series e;
    e.name = course_title(course) + " (tagnav)";
    Series a;
    a.name = e.name;
    for (const double spacing : kAllSpacings) {
      push(e, spacing, spread_of(plan.mean_errors(course, spacing, kEight)));
      push(a, spacing, spread_of(plan.availability(course, spacing, kEight)));
    }
    error.series.push_back(std::move(e));
    availability.series.push_back(std::move(a));
  }
  for (const Course course : kCourses) {
    Series floor;
    floor.name = course_title(course) + ", noise-free (tagnav)";
    for (const double spacing : kAllSpacings)
      push(floor, spacing, spread_of(plan.mean_errors(course, spacing, kEight, true)));
    error.series.push_back(std::move(floor));
  }
  error.series.push_back(published_series("T: 0.7 m at 0.5 m (text)", {0.5}, {0.7}));
  error.series.push_back(published_series("T: about 1.5 m below 2 m spacing (text)",
                                          {0.25, 0.5, 1.0}, {1.5, 1.5, 1.5}));
  availability.series.push_back(published_series("T: no fix at 20 m (text)", {20.0}, {0.0}));
  for (const double spacing : kAllSpacings) {
    const Spread main = spread_of(plan.mean_errors(Course::kMain, spacing, kEight));
    const Spread back = spread_of(plan.mean_errors(Course::kBack, spacing, kEight));
    const Spread main_fix = spread_of(plan.availability(Course::kMain, spacing, kEight));
    const Spread back_fix = spread_of(plan.availability(Course::kBack, spacing, kEight));
    std::string published_error = "–";
    if (spacing == 0.5) published_error = "0.7";
    if (spacing < 2.0 && spacing != 0.5) published_error = "< 1.5 (about 1.5 below 2 m)";
    std::string published_fixes = "–";
    if (spacing == 10.0) published_fixes = "too few to average";
    if (spacing == 20.0) published_fixes = "none";
    const Spread main_floor = spread_of(plan.mean_errors(Course::kMain, spacing, kEight, true));
    const Spread back_floor = spread_of(plan.mean_errors(Course::kBack, spacing, kEight, true));
    table.rows.push_back({spacing, main.mean, number(main.low) + ".." + number(main.high),
                          back.mean, number(back.low) + ".." + number(back.high), main_floor.mean,
                          back_floor.mean, main_fix.mean, back_fix.mean, published_error,
                          published_fixes});
  }
  error.caption =
      "Mean error excluding the first and last estimate of each run (T §IV-A); points: mean "
      "over seeds, bars: min..max of the per-seed means; missing points: no scored epoch. "
      "Noise-free: the same drives with every noise source off (exact RSSI, no collisions, "
      "perfect IMU), the method's own error on these short courses. "
      "Published values are the numbers T's text states (the seed paper carries no figure "
      "images to read values off): 0.7 m at 0.5 m, about 1.5 m below 2 m.";
  availability.caption =
      "Share of the 1 s estimation epochs of the drive with a fix (an antenna needs two "
      "receptions in the " +
      reception_window_text() +
      " reception window, every antenna needs a position for eq. (5)). T: at 10 m "
      "\"the number of successful position estimations is too small\", at 20 m no estimate.";
  table.caption = "Errors: mean over seeds of the per-seed mean; fixes: mean over seeds.";
  out.figures.push_back(std::move(error));
  out.figures.push_back(std::move(availability));
  out.tables.push_back(std::move(table));
  const Spread at_half = spread_of(plan.mean_errors(Course::kBack, 0.5, kEight));
  const Spread at_half_main = spread_of(plan.mean_errors(Course::kMain, 0.5, kEight));
  const Spread floor_main = spread_of(plan.mean_errors(Course::kMain, 0.5, kEight, true));
  const Spread floor_back = spread_of(plan.mean_errors(Course::kBack, 0.5, kEight, true));
  out.messages.push_back("fig6: 8 antennas, 0.5 m spacing: " + number(at_half_main.mean) +
                         " m (main street), " + number(at_half.mean) +
                         " m (backstreet); published 0.7 m. Without any noise the same drives "
                         "give " +
                         number(floor_main.mean) + " m / " + number(floor_back.mean) +
                         " m: the gap is the method on these short drives (eq. (2) velocity "
                         "from a track of 3+ fixes, bootstrap epochs), not the channel.");
}

void fig7(const Plan& plan, report::ExperimentReport& out) {
  Figure figure = make_figure("togashi_fig7_error_vs_signals",
                              "T Fig. 7: error vs received signals, 8 antennas, backstreet",
                              "received signals per estimation (decoded packets in 1 s)",
                              "horizontal error [m]", /*log_x=*/false);
  Table table;
  table.id = "togashi_fig7";
  table.title = "T Fig. 7: error by received-signal count, 8 antennas, backstreet";
  table.columns = {"signals",          "epochs",   "mean error [m]", "min..max over seeds",
                   "epochs < 1 m [%]", "published"};
  // Per bin and seed: the errors of the scored epochs (first and last excluded).
  std::map<int, std::vector<std::vector<double>>> bins;
  int max_count = 0;
  for (const double spacing : kAllSpacings) {
    Series scatter;
    scatter.name = spacing_label(spacing) + " epochs";
    scatter.style = Series::Style::kPoints;
    for (std::size_t s = 0; s < plan.seed_count(); ++s) {
      for (const togashi::EpochResult& e : plan.run(Course::kBack, spacing, s, kEight).timeline) {
        if (!e.fix || e.end) continue;
        scatter.x.push_back(e.packets);
        scatter.y.push_back(e.error_m);
        auto& bin = bins[e.packets / kSignalBin];
        bin.resize(plan.seed_count());
        bin[s].push_back(e.error_m);
        max_count = std::max(max_count, e.packets);
      }
    }
    if (!scatter.x.empty()) figure.series.push_back(std::move(scatter));
  }
  Series binned;
  binned.name = "bin mean (tagnav)";
  binned.style = Series::Style::kLinesPoints;
  for (const auto& [bin, per_seed] : bins) {
    std::vector<double> seed_means;
    std::vector<double> all;
    for (const auto& errors : per_seed) {
      double sum = 0.0;
      for (const double e : errors) sum += e;
      seed_means.push_back(errors.empty() ? kNaN : sum / static_cast<double>(errors.size()));
      all.insert(all.end(), errors.begin(), errors.end());
    }
    Spread s = spread_of(seed_means);
    double pooled = 0.0;
    std::size_t below_1m = 0;
    for (const double e : all) {
      pooled += e;
      if (e < 1.0) ++below_1m;
    }
    s.mean = pooled / static_cast<double>(all.size());  // all epochs of the bin, pooled
    s.low = std::min(s.low, s.mean);
    s.high = std::max(s.high, s.mean);
    const double centre = bin * kSignalBin + 0.5 * (kSignalBin - 1);
    push(binned, centre, s);
    const int first = bin * kSignalBin;
    table.rows.push_back({std::to_string(first) + ".." + std::to_string(first + kSignalBin - 1),
                          static_cast<double>(all.size()), s.mean,
                          number(s.low) + ".." + number(s.high),
                          100.0 * static_cast<double>(below_1m) / static_cast<double>(all.size()),
                          std::string(first > 20 ? "< 1 m" : "–")});
  }
  figure.series.push_back(std::move(binned));
  figure.series.push_back(published_series("T: below 1 m above 20 signals (text)",
                                           {20.0, std::max(33.0, double(max_count))}, {1.0, 1.0}));
  figure.series.back().style = Series::Style::kLines;
  figure.caption =
      "Every scored epoch (first and last of a run excluded) of the 8-antenna backstreet "
      "runs, all spacings and seeds. The count is the number of decoded packets (tag "
      "transmissions) in the 1 s before the estimation; each antenna's eq. (4) uses the "
      "readings of the " +
      reception_window_text() +
      " reception window. Bin mean: all epochs of the bin pooled; bars: "
      "min..max of the per-seed bin means. T: \"when the number of received RFID signals is "
      "larger than 20, the localization error decreases to less than 1 m\" (an upper bound, "
      "drawn as a line).";
  table.caption = "Bins of 5 signals; share of epochs with an error below 1 m.";
  out.figures.push_back(std::move(figure));
  out.tables.push_back(std::move(table));
}

void fig8(const Plan& plan, report::ExperimentReport& out) {
  Figure figure = make_figure("togashi_fig8_signals_vs_spacing",
                              "T Fig. 8: received signals vs tag spacing, 8 antennas, backstreet",
                              "tag spacing [m]", "received signals per estimation", /*log_x=*/true);
  Table table;
  table.id = "togashi_fig8";
  table.title = "T Fig. 8: received signals per 1 s estimation, backstreet";
  table.columns = {"spacing [m]",
                   "max",
                   "upper quartile",
                   "median",
                   "lower quartile",
                   "mean",
                   "readings per antenna per reception window",
                   "published"};
  const std::vector<std::pair<std::string, double>> stats{
      {"max", 1.0}, {"upper quartile", 0.75}, {"median", 0.5}, {"lower quartile", 0.25}};
  std::vector<Series> series(stats.size());
  for (std::size_t k = 0; k < stats.size(); ++k) series[k].name = stats[k].first + " (tagnav)";
  for (const double spacing : kAllSpacings) {
    std::vector<std::vector<double>> per_stat(stats.size());
    std::vector<double> means;
    std::vector<double> window_readings;
    for (std::size_t s = 0; s < plan.seed_count(); ++s) {
      const DriveResult& drive = plan.drive(Course::kBack, spacing, s);
      std::vector<double> counts(drive.packets_per_s.begin(), drive.packets_per_s.end());
      for (std::size_t k = 0; k < stats.size(); ++k)
        per_stat[k].push_back(percentile_of(counts, stats[k].second));
      double sum = 0.0;
      for (const double c : counts) sum += c;
      means.push_back(counts.empty() ? kNaN : sum / static_cast<double>(counts.size()));
      const RunResult& run = plan.run(Course::kBack, spacing, s, kEight);
      double duration = 0.0;
      for (const togashi::EpochResult& e : run.timeline) duration = std::max(duration, e.t);
      // Readings per antenna in one reception window: all readings / 8 antennas /
      // (duration / window).
      window_readings.push_back(duration > 0.0 ? static_cast<double>(drive.readings) / 8.0 /
                                                     (duration / reception_window_s())
                                               : kNaN);
    }
    std::vector<Cell> row{spacing};
    for (std::size_t k = 0; k < stats.size(); ++k) {
      const Spread sp = spread_of(per_stat[k]);
      push(series[k], spacing, sp);
      row.emplace_back(sp.mean);
    }
    row.emplace_back(spread_of(means).mean);
    row.emplace_back(spread_of(window_readings).mean);
    row.emplace_back(std::string(
        spacing == kAllSpacings.front() ? "saturates: max about 33, quartile about 10" : "–"));
    table.rows.push_back(std::move(row));
  }
  for (Series& s : series) figure.series.push_back(std::move(s));
  figure.series.push_back(
      published_series("T: max saturates at about 33 (text)", {kAllSpacings.front()}, {33.0}));
  figure.series.push_back(
      published_series("T: quartile saturates at about 10 (text)", {kAllSpacings.front()}, {10.0}));
  figure.caption =
      "Decoded packets in each 1 s estimation interval of the drive; per seed the max and "
      "quartiles over the intervals, then mean (points) and min..max (bars) over seeds. T "
      "gives the asymptotes of its exponential regression (max about 33, quartile about 10) "
      "as spacing shrinks; they are drawn at the densest spacing. T does not say which "
      "quartile; both are shown.";
  table.caption =
      "Means over seeds. The last numeric column is what one antenna's eq. (4) works with: "
      "its readings in the " +
      reception_window_text() + " reception window (readings / 8 / (duration / window)).";
  out.figures.push_back(std::move(figure));
  out.tables.push_back(std::move(table));
}

void fig9(const Plan& plan, report::ExperimentReport& out) {
  Figure figure =
      make_figure("togashi_fig9_antennas", "T Fig. 9: error vs number of antennas, backstreet",
                  "on-car antennas", "mean horizontal error [m]", /*log_x=*/false);
  Table table;
  table.id = "togashi_fig9";
  table.title = "T Fig. 9: 4 vs 8 antennas, backstreet";
  table.columns = {"spacing [m]",     "4 antennas [m]",          "8 antennas [m]",
                   "8 better by [%]", "min..max over seeds [%]", "published [%]"};
  std::vector<double> improvements;
  for (const double spacing : kTimelineSpacings) {
    Series series;
    series.name = spacing_label(spacing) + " (tagnav)";
    const std::vector<double> four = plan.mean_errors(Course::kBack, spacing, kFour);
    const std::vector<double> eight = plan.mean_errors(Course::kBack, spacing, kEight);
    const Spread s4 = spread_of(four);
    const Spread s8 = spread_of(eight);
    push(series, 4.0, s4);
    push(series, 8.0, s8);
    figure.series.push_back(std::move(series));
    std::vector<double> paired;  // per seed, same drive: 1 - e8 / e4
    for (std::size_t s = 0; s < four.size(); ++s)
      paired.push_back(100.0 * (1.0 - eight[s] / four[s]));
    const Spread p = spread_of(paired);
    const double better = 100.0 * (1.0 - s8.mean / s4.mean);
    if (std::isfinite(better)) improvements.push_back(better);
    table.rows.push_back({spacing, s4.mean, s8.mean, better,
                          number(p.low, 0) + ".." + number(p.high, 0),
                          std::string("30 (average over spacings)")});
  }
  const Spread average = spread_of(improvements);
  table.rows.push_back({std::string("average"), kNaN, kNaN, average.mean,
                        number(average.low, 0) + ".." + number(average.high, 0),
                        std::string("30")});
  figure.series.push_back(published_series(
      "T: 15 antennas may reach 0.1 m at 0.25 m (text, extrapolation)", {15.0}, {0.1}));
  figure.caption =
      "Mean error (first and last estimate excluded) with 4 and 8 antennas on the same "
      "drives: the 4-antenna runs keep the corner antennas' readings of the 8-antenna drive "
      "(T Table IV notes a, b), so the comparison is paired. Bars: min..max of per-seed "
      "means. T: 8 antennas improve the average by 30 %; the only absolute published number "
      "is the extrapolation to 15 antennas.";
  table.caption = "Improvement = 1 - e8/e4 of the means over seeds; range: per-seed pairs.";
  out.figures.push_back(std::move(figure));
  out.tables.push_back(std::move(table));
  out.messages.push_back("fig9: 8 antennas better than 4 by " + number(average.mean, 0) +
                         " % on average over spacings 0.25-5 m; published 30 %.");
}

void fig10(const Plan& plan, report::ExperimentReport& out) {
  Figure figure = make_figure("togashi_fig10_cutoff",
                              "T Fig. 10: error vs distance cut-off B, 8 antennas, backstreet",
                              "cut-off B [m] (40 = none: the communication range)",
                              "mean horizontal error [m]", /*log_x=*/false);
  Table table;
  table.id = "togashi_fig10";
  table.title = "T Fig. 10: distance cut-off B, 8 antennas, backstreet";
  table.columns = {"spacing [m]",  "B [m]",         "mean error [m]",
                   "min..max [m]", "max error [m]", "better than none [%]",
                   "published"};
  for (const double spacing : kCutoffSpacings) {
    Series series;
    series.name = spacing_label(spacing) + " (tagnav)";
    const Spread none = spread_of(plan.mean_errors(Course::kBack, spacing, kEight));
    for (const double b : kCutoffs) {
      const RunConfig config = b == kNoCutoffB ? kEight : RunConfig{8, b};
      const Spread s = spread_of(plan.mean_errors(Course::kBack, spacing, config));
      push(series, b, s);
      std::vector<double> max_errors;
      for (std::size_t k = 0; k < plan.seed_count(); ++k) {
        const RunResult& r = plan.run(Course::kBack, spacing, k, config);
        max_errors.push_back(r.scored > 0 ? r.max_error_m : kNaN);
      }
      std::string published = "–";
      if (spacing == 0.25 && b == 30.0) published = "0.6 (8.5 % better than none)";
      if (spacing == 0.25 && b == kNoCutoffB) published = "about 0.66 (0.6 / (1 - 0.085))";
      table.rows.push_back({spacing, b == kNoCutoffB ? Cell{std::string("none")} : Cell{b}, s.mean,
                            number(s.low) + ".." + number(s.high), spread_of(max_errors).mean,
                            100.0 * (1.0 - s.mean / none.mean), published});
    }
    figure.series.push_back(std::move(series));
  }
  figure.series.push_back(
      published_series("T: 0.6 m at 0.25 m with B = 30 m (text)", {30.0}, {0.6}));
  figure.series.push_back(published_series(
      "T: about 0.66 m at 0.25 m without B (derived from the 8.5 %)", {kNoCutoffB}, {0.6 / 0.915}));
  figure.caption =
      "Receptions whose eq. (1) distance exceeds B are dropped before eq. (3). B values "
      "are not stated in T; 10-35 m every 5 m and none. With the free-space eq. (1) and the "
      "profile's -102 dBm sensitivity no RSSI maps beyond 40 m, so B = 40 m is no cut-off. "
      "Bars: min..max of per-seed means.";
  table.caption = "Max error: mean over seeds of each run's maximum (T: B helps most there).";
  out.figures.push_back(std::move(figure));
  out.tables.push_back(std::move(table));
}

void table5(report::ExperimentReport& out) {
  // T Table V: eq. (1) with r(1) = -70 dBm, free space (n = 2).
  const ranging::FreeSpaceModel model(-70.0, 0.0);
  const std::vector<std::pair<double, double>> published_zero{
      {-110.0, 100.0}, {-100.0, 31.6}, {-90.0, 10.0}, {-80.0, 3.16}, {-70.0, 1.0}};
  const std::vector<double> published_plus_one{89.1, 28.2, 8.91, 2.82, 0.89};
  Table table;
  table.id = "togashi_table5";
  table.title = "T Table V: RSSI and the distance of eq. (1)";
  table.columns = {"RSSI [dBm]",   "distance [m]",  "published [m]", "RSSI + 1 dB [dBm]",
                   "distance [m]", "published [m]", "change [%]"};
  table.precision = 3;
  for (std::size_t i = 0; i < published_zero.size(); ++i) {
    const double rssi = published_zero[i].first;
    const double d0 = model.distance(rssi);
    const double d1 = model.distance(rssi + 1.0);
    table.rows.push_back({rssi, d0, published_zero[i].second, rssi + 1.0, d1, published_plus_one[i],
                          100.0 * (d1 / d0 - 1.0)});
  }
  table.caption =
      "ranging::FreeSpaceModel(r(1) = -70 dBm): d = 10^((r(1) - r)/20), T eq. (1). A 1 dB "
      "rise shortens every distance by the same 10.9 % (10^(-1/20)), i.e. by 11 m at 100 m "
      "but 0.11 m at 1 m: why far tags hurt and the cut-off B of Fig. 10 helps.";
  out.tables.push_back(std::move(table));
}

std::string profile_summary() {
  const sim::ChannelOptions c = sim::channel_profile(sim::Profile::kTogashi);
  const sim::SensorOptions s = sim::sensor_profile(sim::Profile::kTogashi);
  char text[512];
  std::snprintf(text, sizeof text,
                "profile `togashi`: shadowing %.1f dB (decorrelation %.1f m), Rician K %.1f dB, "
                "r(1) spread %.1f dB, air time %.1f ms, capture %.1f dB, RSSI step %.1f dB, "
                "accelerometer noise %.3f m/s^2, gyro noise %.2f deg/s",
                c.shadowing_sigma_db, c.shadowing_decorrelation_m, c.rician_k_db, c.r1_spread_db,
                1e3 * c.air_time_s, c.capture_threshold_db, c.quantisation_step,
                s.imu.accel_noise_mps2, s.imu.gyro_noise_radps * 180.0 / 3.14159265358979323846);
  return text;
}

}  // namespace

std::vector<ExperimentInfo> togashi_experiments() { return experiments(); }

report::ExperimentReport reproduce_togashi(const ReproOptions& options) {
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> selected;
  for (const ExperimentInfo& info : experiments()) {
    if (options.only.empty() ||
        std::find(options.only.begin(), options.only.end(), info.id) != options.only.end())
      selected.push_back(info.id);
  }
  for (const std::string& id : options.only) {
    if (std::none_of(experiments().begin(), experiments().end(),
                     [&](const ExperimentInfo& info) { return info.id == id; })) {
      std::string known;
      for (const ExperimentInfo& info : experiments())
        known += (known.empty() ? "" : ", ") + info.id;
      throw Error("", 0, "only", "unknown Togashi experiment '" + id + "' (known: " + known + ")");
    }
  }

  Plan plan;
  for (const std::string& id : selected) plan_experiment(plan, id);
  plan.run(options);

  report::ExperimentReport out;
  out.title = "Togashi et al.: reproduction";
  const auto has = [&](const char* id) {
    return std::find(selected.begin(), selected.end(), id) != selected.end();
  };
  if (has("table5")) table5(out);
  if (has("fig5")) fig5(plan, out);
  if (has("fig6")) fig6(plan, out);
  if (has("fig7")) fig7(plan, out);
  if (has("fig8")) fig8(plan, out);
  if (has("fig9")) fig9(plan, out);
  if (has("fig10")) fig10(plan, out);

  double simulate_s = 0.0;
  double estimate_s = 0.0;
  for (const DriveResult& r : plan.results()) {
    simulate_s += r.simulate_s;
    estimate_s += r.estimate_s;
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string seeds;
  for (const std::uint64_t seed : options.seeds)
    seeds += (seeds.empty() ? "" : ", ") + std::to_string(seed);
  std::string experiments_run;
  for (const std::string& id : selected)
    experiments_run += (experiments_run.empty() ? "" : ", ") + id;
  out.summary = "Experiments " + experiments_run +
                " of T (Togashi, Borcea, Yamada) on the "
                "simulated courses `scenarios/togashi_{main,back}_*.yaml` (T Tables II and "
                "IV), seeds " +
                seeds + ". " + std::to_string(plan.drive_count()) + " drives x " +
                std::to_string(plan.seed_count()) + " seeds simulated once each, " +
                std::to_string(plan.run_count()) +
                " `togashi` runs with the estimator's "
                "default options. " +
                profile_summary() + ". Wall time " + number(wall_s, 1) + " s on " +
                std::to_string(options.threads) + " thread(s) (CPU: simulation " +
                number(simulate_s, 1) + " s, estimation " + number(estimate_s, 1) + " s).";
  for (const Figure& figure : out.figures) report::validate(figure);
  for (const Table& table : out.tables) report::validate(table);
  if (plan.drive_count() > 0) {
    out.messages.push_back(
        "4-antenna runs use the four corner antennas' readings of the 8-antenna drives (T "
        "Table IV note a = the corners of note b), so 4 vs 8 antennas is a paired comparison "
        "on the same tag phases, collisions and shadowing.");
    out.messages.push_back(
        "The method is not exact without noise: pair-wise points are projections of the "
        "antenna onto tag lines (decimetres for a car at rest, docs/methods/togashi.md, "
        "Findings), and on T's 7-10 s drives the eq. (2) velocity from a short track of "
        "fixes adds metres (fig6 noise-free series; docs/reproduction/togashi.md).");
  }
  return out;
}

}  // namespace tagnav::repro
