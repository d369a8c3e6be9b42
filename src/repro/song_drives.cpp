// S Tables 2-4 and Fig. 16: simulated drives through S's straight and comprehensive tunnels,
// every method scored in the tunnel, mean and min..max over seeds beside the published values.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "song_experiments.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/repro/presets.hpp"

namespace tagnav::repro::song {
namespace {

std::string display_name(const std::string& method) {
  static const std::map<std::string, std::string> names{{"rfid-ekf", "RFID-EKF"},
                                                        {"fusion-ekf", "Fusion-EKF"},
                                                        {"fukf", "FUKF"},
                                                        {"dr", "DR"},
                                                        {"multilateration", "multi-lateration"}};
  const auto it = names.find(method);
  return it == names.end() ? method : it->second;
}

// Published figures of one row; NaN where the paper gives none.
struct Published {
  double max_m = std::nan(""), rms_m = std::nan(""), rate_hz = std::nan("");
};

// One row of a drive table: a method on the drives `job_indices` (one per seed).
struct RowSpec {
  std::string label;   // row label (method, layout)
  std::size_t method;  // index into the jobs' methods
  std::vector<std::size_t> jobs;
  Published published;
};

struct RowFigures {
  Spread rms, max, rate, availability, speed_rms;
  std::size_t tags = 0;
};

RowFigures row_figures(const RowSpec& row, const std::vector<DriveOutcome>& outcomes) {
  std::vector<double> rms, max, rate, availability, speed;
  RowFigures f;
  for (const std::size_t j : row.jobs) {
    const auto& metrics = outcomes[j].methods[row.method].in_tunnel;
    const bool scored = metrics.epochs_scored > 0;
    rms.push_back(scored ? metrics.horizontal.rms : std::nan(""));
    max.push_back(scored ? metrics.horizontal.max : std::nan(""));
    rate.push_back(scored ? metrics.output_rate_hz : std::nan(""));
    availability.push_back(metrics.fix_availability);
    speed.push_back(metrics.speed_abs.count > 0 ? metrics.speed_abs.rms : std::nan(""));
    f.tags = outcomes[j].tags;
  }
  f.rms = spread(rms);
  f.max = spread(max);
  f.rate = spread(rate);
  f.availability = spread(availability);
  f.speed_rms = spread(speed);
  return f;
}

const std::vector<std::string> kErrorColumns{"RMS [m]", "RMS min", "RMS max", "RMS (published)",
                                             "max [m]", "max min", "max max", "max (published)"};

void append_error_cells(std::vector<report::Cell>& cells, const RowFigures& f, const Published& p) {
  for (const double v :
       {f.rms.mean, f.rms.min, f.rms.max, p.rms_m, f.max.mean, f.max.min, f.max.max, p.max_m})
    cells.emplace_back(v);
}

std::string seeds_text(const std::vector<std::uint64_t>& seeds) {
  std::string text = std::to_string(seeds.size()) + " seed" + (seeds.size() == 1 ? "" : "s") + " (";
  for (std::size_t i = 0; i < seeds.size(); ++i) text += (i ? ", " : "") + std::to_string(seeds[i]);
  return text + ")";
}

std::string window_text(const std::vector<DriveOutcome>& outcomes,
                        const std::vector<std::size_t>& jobs) {
  if (jobs.empty()) return "";
  const auto& w = outcomes[jobs.front()].window;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.1f-%.1f s", w.first, w.second);
  return buffer;
}

std::string pattern_preset(int pattern) {
  const std::string prefix = "song_pattern" + std::to_string(pattern) + "_";
  for (const auto& name : preset_names()) {
    if (name.rfind(prefix, 0) == 0) return name;
  }
  throw InternalError("song reproduction: no preset " + prefix + "*");
}

// RMS bar-like figure: x = row number, our mean with its min..max band, published beside.
report::Figure rms_figure(const std::string& id, const std::string& title,
                          const std::vector<RowSpec>& rows, const std::vector<RowFigures>& figures,
                          const std::string& caption) {
  report::Figure figure;
  figure.id = id;
  figure.title = title;
  figure.y_label = "RMS horizontal error in the tunnel [m]";
  std::string x_label = "method (";
  std::vector<double> x, published;
  std::vector<Spread> ours;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    x.push_back(static_cast<double>(i + 1));
    ours.push_back(figures[i].rms);
    published.push_back(rows[i].published.rms_m);
    x_label += (i ? ", " : "") + std::to_string(i + 1) + " " + rows[i].label;
  }
  figure.x_label = x_label + ")";
  figure.series.push_back(spread_series("tagnav (mean, min..max over seeds)", x, ours));
  figure.series.push_back(published_series("S (published)", x, published));
  figure.caption = caption;
  return figure;
}

}  // namespace

// S eq. (38) read plainly: the linear least-squares solution of the equation group, kept
// whatever it is (no Gauss-Newton, no wild-fix rejection; docs/methods/multilateration.md).
constexpr const char* kPlainEq38 = "multilateration {max_iterations: 0, reject_wild_fixes: false}";

DriveExperiment table2_experiment(const std::vector<std::uint64_t>& seeds) {
  DriveExperiment e;
  e.id = "table2";
  for (const auto seed : seeds) {
    e.jobs.push_back({"song_comprehensive_walls",
                      Layout::kPreset,
                      seed,
                      {"rfid-ekf", "multilateration", kPlainEq38},
                      false,
                      {}});
  }
  e.assemble = [seeds](const std::vector<DriveOutcome>& outcomes, report::ExperimentReport& out) {
    std::vector<std::size_t> all(outcomes.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    const std::vector<RowSpec> rows{
        {"RFID-EKF", 0, all, {9.27, 5.07, 1.0}},
        {"multi-lateration", 1, all, {20.28, 9.72, 1.0}},
        {"multi-lateration, plain S eq. (38) (not our default)", 2, all, {20.28, 9.72, 1.0}}};
    report::Table table;
    table.id = "song_table2";
    table.title = "S Table 2: RFID-EKF vs multi-lateration, comprehensive tunnel, in the tunnel";
    table.columns = {"algorithm"};
    table.columns.insert(table.columns.end(), kErrorColumns.begin(), kErrorColumns.end());
    table.columns.insert(table.columns.end(), {"availability", "RMS gain over multi-lateration [%]",
                                               "RMS gain (published) [%]"});
    std::vector<RowFigures> figures;
    for (const auto& row : rows) figures.push_back(row_figures(row, outcomes));
    // Gain of the RFID-EKF over the multi-lateration of row `ml_row` (1 or 2), per seed.
    auto gain_over = [&](std::size_t ml_row) {
      std::vector<double> gains;
      for (const auto& o : outcomes) {
        const double ekf = o.methods[0].in_tunnel.horizontal.rms;
        const auto& ml = o.methods[ml_row].in_tunnel;
        gains.push_back(ml.epochs_scored > 0 && ml.horizontal.rms > 0
                            ? 100.0 * (1.0 - ekf / ml.horizontal.rms)
                            : std::nan(""));
      }
      return spread(gains);
    };
    const Spread gain = gain_over(1);
    const Spread gain_plain = gain_over(2);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      std::vector<report::Cell> cells{rows[i].label};
      append_error_cells(cells, figures[i], rows[i].published);
      cells.push_back(figures[i].availability.mean);
      // The gain is a property of a pair: on the RFID-EKF row over our multi-lateration (as
      // before), on the plain row over that one, NaN ("–") on our multi-lateration's row.
      const double ours = i == 0 ? gain.mean : i == 2 ? gain_plain.mean : std::nan("");
      cells.emplace_back(ours);
      cells.emplace_back(i == 1 ? std::nan("") : 100.0 * (1.0 - 5.07 / 9.72));
      table.rows.push_back(std::move(cells));
    }
    const std::string what = "song_comprehensive_walls (42 walls tags, 8 km/h), " +
                             seeds_text(seeds) + "; scored in the tunnel (" +
                             window_text(outcomes, all) + " for the first seed; S: 7-68 s), 1 Hz.";
    table.caption = what +
                    " Availability: share of 1 Hz epochs with a fix. Gain = 1 - RMS(EKF)/"
                    "RMS(multi-lateration) per seed, mean (S: \"about 48 %\"); on the last row "
                    "the same EKF's gain over that multi-lateration. Last row: S eq. (38) read "
                    "plainly, linear least squares kept whatever it is (no Gauss-Newton, no "
                    "wild-fix rejection: multilateration {max_iterations: 0, reject_wild_fixes: "
                    "false}), S's published figures repeated beside it.";
    out.tables.push_back(std::move(table));
    out.figures.push_back(
        rms_figure("song_table2_rms", "S Table 2: RMS error in the tunnel", rows, figures, what));
    out.messages.push_back(
        "S Table 2 prints the multi-lateration maximum as 20.28 m, its text as 20.18 m; the table "
        "value is used.");
    char buffer[640];
    std::snprintf(buffer, sizeof buffer,
                  "S Table 2: RFID-EKF RMS gain over our multi-lateration %.0f %%, over S's plain "
                  "eq. (38) %.0f %% (S: 48 %%). Ours drops the wild fixes the plain reading keeps; "
                  "the 1 Hz random-walk EKF lags and linearises once per update "
                  "(docs/reproduction/song.md).",
                  gain.mean, gain_plain.mean);
    out.messages.emplace_back(buffer);
  };
  return e;
}

DriveExperiment table3_experiment(const std::vector<std::uint64_t>& seeds) {
  DriveExperiment e;
  e.id = "table3";
  for (const auto seed : seeds) {
    e.jobs.push_back({"song_straight_walls",
                      Layout::kPreset,
                      seed,
                      {"rfid-ekf", "fusion-ekf", "dr", "fukf"},
                      false,
                      {}});
    e.jobs.push_back({"song_straight_clustered", Layout::kPreset, seed, {"fukf"}, false, {}});
  }
  e.assemble = [seeds](const std::vector<DriveOutcome>& outcomes, report::ExperimentReport& out) {
    std::vector<std::size_t> walls, clustered;
    for (std::size_t i = 0; i < outcomes.size(); ++i) (i % 2 == 0 ? walls : clustered).push_back(i);
    const std::vector<RowSpec> rows{
        {"RFID-EKF", 0, walls, {7.83, 4.22, 1.0}},
        {"Fusion-EKF", 1, walls, {2.94, 2.03, 10.0}},
        {"FUKF", 0, clustered, {3.41, 2.20, 10.0}},
        {"DR", 2, walls, {7.92, 6.04, 10.0}},
        {"FUKF on the walls layout (not in S)", 3, walls, {}},
    };
    const std::vector<bool> velocity{false, true, true, true, true};
    report::Table table;
    table.id = "song_table3";
    table.title = "S Table 3: straight tunnel, RFID-EKF / Fusion-EKF / FUKF / DR";
    table.columns = {"algorithm", "tags"};
    table.columns.insert(table.columns.end(), kErrorColumns.begin(), kErrorColumns.end());
    table.columns.insert(table.columns.end(), {"velocity information", "rate [Hz]",
                                               "rate (published) [Hz]", "speed RMS [m/s]"});
    std::vector<RowFigures> figures;
    for (const auto& row : rows) figures.push_back(row_figures(row, outcomes));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      std::vector<report::Cell> cells{rows[i].label, static_cast<double>(figures[i].tags)};
      append_error_cells(cells, figures[i], rows[i].published);
      cells.emplace_back(std::in_place_index<0>, velocity[i] ? "yes" : "no");
      cells.push_back(figures[i].rate.mean);
      cells.push_back(rows[i].published.rate_hz);
      cells.push_back(figures[i].speed_rms.mean);
      table.rows.push_back(std::move(cells));
    }
    const std::string what =
        "song_straight_walls (42 tags) for RFID-EKF, Fusion-EKF and DR, "
        "song_straight_clustered (16 tags) for FUKF as in S; " +
        seeds_text(seeds) + "; scored in the tunnel (" + window_text(outcomes, walls) +
        " for the first seed).";
    table.caption = what +
                    " The last row (FUKF on the 42-tag layout) is not in S: it separates "
                    "the filter from the layout.";
    out.tables.push_back(std::move(table));
    out.figures.push_back(rms_figure("song_table3_rms", "S Table 3: RMS error, straight tunnel",
                                     std::vector<RowSpec>(rows.begin(), rows.end() - 1),
                                     std::vector<RowFigures>(figures.begin(), figures.end() - 1),
                                     what));
    auto ratio = [&](std::size_t a, std::size_t b) {
      return figures[a].rms.mean / figures[b].rms.mean;
    };
    char buffer[512];
    std::snprintf(
        buffer, sizeof buffer,
        "S Table 3 RMS ratios, tagnav (published): Fusion-EKF/RFID-EKF %.2f (0.48), "
        "FUKF/Fusion-EKF %.2f (1.08), RFID-EKF/DR %.2f (0.70), Fusion-EKF/DR %.2f (0.34).",
        ratio(1, 0), ratio(2, 1), ratio(0, 3), ratio(1, 3));
    out.messages.emplace_back(buffer);
  };
  return e;
}

DriveExperiment table4_experiment(const std::vector<std::uint64_t>& seeds) {
  // S Table 4 (max, RMS) per pattern for RFID-EKF, Fusion-EKF, FUKF, DR.
  static constexpr double kPublished[7][4][2] = {
      {{9.27, 4.07}, {2.91, 1.77}, {2.99, 1.91}, {11.70, 6.46}},
      {{9.51, 4.13}, {3.03, 2.09}, {3.26, 2.47}, {11.97, 6.15}},
      {{8.63, 4.00}, {2.92, 1.74}, {2.93, 2.01}, {10.62, 6.62}},
      {{11.01, 5.27}, {3.62, 2.82}, {3.91, 2.84}, {11.76, 6.48}},
      {{10.78, 5.58}, {4.04, 2.97}, {4.05, 3.12}, {11.49, 6.52}},
      {{11.13, 5.63}, {4.01, 3.05}, {4.42, 3.36}, {11.27, 6.14}},
      {{10.89, 5.12}, {3.99, 3.12}, {4.07, 3.31}, {11.78, 6.16}}};
  DriveExperiment e;
  e.id = "table4";
  // Job order: pattern-major, then seed, then (walls, clustered).
  for (int p = 1; p <= 7; ++p) {
    const std::string preset = pattern_preset(p);
    for (const auto seed : seeds) {
      e.jobs.push_back(
          {preset, Layout::kPreset, seed, {"rfid-ekf", "fusion-ekf", "dr"}, false, {}});
      e.jobs.push_back({preset, Layout::kClustered, seed, {"fukf"}, false, {}});
    }
  }
  const std::size_t n_seeds = seeds.size();
  e.assemble = [seeds, n_seeds](const std::vector<DriveOutcome>& outcomes,
                                report::ExperimentReport& out) {
    report::Table table;
    table.id = "song_table4";
    table.title = "S Table 4: the seven motion patterns of the comprehensive test";
    table.columns = {"pattern", "motion", "algorithm"};
    table.columns.insert(table.columns.end(), kErrorColumns.begin(), kErrorColumns.end());
    const char* method_names[4] = {"RFID-EKF", "Fusion-EKF", "FUKF", "DR"};
    std::vector<double> x;
    std::vector<std::vector<Spread>> ours(4);
    std::vector<std::vector<double>> published(4);
    for (int p = 0; p < 7; ++p) {
      std::vector<std::size_t> walls, clustered;
      for (std::size_t s = 0; s < n_seeds; ++s) {
        walls.push_back((static_cast<std::size_t>(p) * n_seeds + s) * 2);
        clustered.push_back((static_cast<std::size_t>(p) * n_seeds + s) * 2 + 1);
      }
      const std::string preset = pattern_preset(p + 1);
      const std::vector<RowSpec> rows{
          {"RFID-EKF", 0, walls, {kPublished[p][0][0], kPublished[p][0][1], 1.0}},
          {"Fusion-EKF", 1, walls, {kPublished[p][1][0], kPublished[p][1][1], 10.0}},
          {"FUKF", 0, clustered, {kPublished[p][2][0], kPublished[p][2][1], 10.0}},
          {"DR", 2, walls, {kPublished[p][3][0], kPublished[p][3][1], 10.0}}};
      x.push_back(p + 1.0);
      for (std::size_t m = 0; m < rows.size(); ++m) {
        const RowFigures f = row_figures(rows[m], outcomes);
        std::vector<report::Cell> cells{static_cast<double>(p + 1), preset, method_names[m]};
        append_error_cells(cells, f, rows[m].published);
        table.rows.push_back(std::move(cells));
        ours[m].push_back(f.rms);
        published[m].push_back(rows[m].published.rms_m);
      }
    }
    table.caption =
        "Presets song_pattern1..7 (comprehensive tunnel, 42 walls tags; FUKF on the "
        "same drive with S's clustered 16-tag layout), " +
        seeds_text(seeds) +
        ", scored in the tunnel. S's 21 tests are three per pattern; their speeds are "
        "not given (ours: docs/scenarios.md).";
    report::Figure figure;
    figure.id = "song_table4_rms";
    figure.title = "S Table 4: RMS error per motion pattern";
    figure.x_label = "motion pattern (S Table 4 row)";
    figure.y_label = "RMS horizontal error in the tunnel [m]";
    for (std::size_t m = 0; m < 4; ++m) {
      auto series = spread_series(std::string(method_names[m]) + " (tagnav)", x, ours[m]);
      series.style = report::Series::Style::kLinesPoints;
      figure.series.push_back(std::move(series));
      auto pub =
          published_series(std::string(method_names[m]) + " (S, published)", x, published[m]);
      pub.style = report::Series::Style::kLinesPoints;
      figure.series.push_back(std::move(pub));
    }
    figure.caption = table.caption;
    out.tables.push_back(std::move(table));
    out.figures.push_back(std::move(figure));
  };
  return e;
}

DriveExperiment fig16_experiment(const std::vector<std::uint64_t>& seeds) {
  DriveExperiment e;
  e.id = "fig16";
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    e.jobs.push_back({"song_comprehensive_clustered",
                      Layout::kPreset,
                      seeds[i],
                      {"fukf", "fusion-ekf"},
                      i == 0,
                      {}});
  }
  e.assemble = [seeds](const std::vector<DriveOutcome>& outcomes, report::ExperimentReport& out) {
    // Raw wheel samples at 100 Hz are thinned to the filters' 10 Hz for the time line.
    constexpr std::size_t kWheelThinning = 10;
    report::Figure figure;
    figure.id = "song_fig16_speed_error";
    figure.title = "S Fig. 16: speed error, raw wheel speed vs FUKF estimate (first seed)";
    figure.x_label = "time [s]";
    figure.y_label = "speed error [m/s]";
    const DriveOutcome& first = outcomes.front();
    report::Series raw;
    raw.name = "raw wheel speed";
    raw.style = report::Series::Style::kLines;
    for (std::size_t i = 0; i < first.wheel.t.size(); i += kWheelThinning) {
      raw.x.push_back(first.wheel.t[i]);
      raw.y.push_back(first.wheel.error_mps[i]);
    }
    figure.series.push_back(std::move(raw));
    for (std::size_t m = 0; m < first.methods.size(); ++m) {
      report::Series s;
      s.name = display_name(first.methods[m].method) + " estimate";
      s.style = report::Series::Style::kLines;
      for (const auto& epoch : first.methods[m].series) {
        if (!epoch.has_speed) continue;
        s.x.push_back(epoch.t);
        s.y.push_back(epoch.speed_error_mps);
      }
      figure.series.push_back(std::move(s));
    }
    figure.caption = "song_comprehensive_clustered (S's 16-tag layout, 8 km/h), seed " +
                     std::to_string(seeds.front()) +
                     ": wheel reading minus true speed (every 10th 100 Hz sample) and |v| of the "
                     "estimate minus true speed at 10 Hz.";

    report::Table table;
    table.id = "song_fig16_speed";
    table.title = "S Fig. 16: speed error in the tunnel, raw wheel speed vs filtered";
    table.columns = {"speed source", "RMS [m/s]", "RMS min", "RMS max", "max |error| [m/s]"};
    std::vector<double> rms, max;
    for (const auto& o : outcomes) {
      rms.push_back(o.wheel.in_tunnel_count > 0 ? o.wheel.in_tunnel_rms_mps : std::nan(""));
      max.push_back(o.wheel.in_tunnel_max_abs_mps);
    }
    Spread r = spread(rms), mx = spread(max);
    table.rows.push_back({std::string("raw wheel speed"), r.mean, r.min, r.max, mx.mean});
    for (std::size_t m = 0; m < first.methods.size(); ++m) {
      rms.clear();
      max.clear();
      for (const auto& o : outcomes) {
        const auto& speed = o.methods[m].in_tunnel.speed_abs;
        rms.push_back(speed.count > 0 ? speed.rms : std::nan(""));
        max.push_back(speed.count > 0 ? speed.max : std::nan(""));
      }
      r = spread(rms);
      mx = spread(max);
      table.rows.push_back(
          {display_name(first.methods[m].method) + " estimate", r.mean, r.min, r.max, mx.mean});
    }
    table.precision = 3;
    table.caption = "Over " + seeds_text(seeds) +
                    ", in the tunnel. S shows the curves only (no numbers): the filtered speed is "
                    "\"significantly improved over the measured results of wheel sensors\".";
    out.tables.push_back(std::move(table));
    out.figures.push_back(std::move(figure));
  };
  return e;
}

DriveExperiment nonholonomic_experiment(const std::vector<std::uint64_t>& seeds) {
  // Not in S: the Table 3 and Table 4 drives of the three methods that use the vehicle
  // sensors, each run without and with the non-holonomic pseudo-measurement (σ below),
  // everything else as in those tables (same drives, seeds, starts and layouts).
  constexpr const char* kOn = "{nonholonomic_sigma_mps: 0.2}";
  struct Group {
    std::string label, preset, fukf_preset;
    Layout fukf_layout;  // as Tables 3 and 4 run FUKF
  };
  std::vector<Group> groups{
      {"Table 3", "song_straight_walls", "song_straight_clustered", Layout::kPreset}};
  for (int p = 1; p <= 7; ++p) {
    groups.push_back({"Table 4 pattern " + std::to_string(p), pattern_preset(p), pattern_preset(p),
                      Layout::kClustered});
  }
  DriveExperiment e;
  e.id = "nonholonomic";
  // Job order: group-major, then seed, then (off, on) x (walls: fusion-ekf, dr; clustered: fukf).
  for (const auto& group : groups) {
    for (const auto seed : seeds) {
      for (const char* options : {"", kOn}) {
        e.jobs.push_back(
            {group.preset, Layout::kPreset, seed, {"fusion-ekf", "dr"}, false, options});
        e.jobs.push_back({group.fukf_preset, group.fukf_layout, seed, {"fukf"}, false, options});
      }
    }
  }
  const std::size_t n_seeds = seeds.size();
  e.assemble = [seeds, groups, n_seeds](const std::vector<DriveOutcome>& outcomes,
                                        report::ExperimentReport& out) {
    report::Table table;
    table.id = "song_nonholonomic";
    table.title =
        "Not in S: non-holonomic pseudo-measurement (lateral velocity 0, sigma 0.2 m/s) off / on";
    table.columns = {"drives",     "algorithm",  "RMS off [m]", "RMS off min", "RMS off max",
                     "RMS on [m]", "RMS on min", "RMS on max",  "max off [m]", "max on [m]"};
    const char* names[3] = {"Fusion-EKF", "DR", "FUKF"};
    for (std::size_t g = 0; g < groups.size(); ++g) {
      for (std::size_t m = 0; m < 3; ++m) {
        RowFigures f[2];
        for (std::size_t on = 0; on < 2; ++on) {
          RowSpec row;
          row.method = m == 2 ? 0 : m;
          for (std::size_t s = 0; s < n_seeds; ++s) {
            row.jobs.push_back(((g * n_seeds + s) * 2 + on) * 2 + (m == 2 ? 1 : 0));
          }
          f[on] = row_figures(row, outcomes);
        }
        table.rows.push_back({groups[g].label, std::string(names[m]), f[0].rms.mean, f[0].rms.min,
                              f[0].rms.max, f[1].rms.mean, f[1].rms.min, f[1].rms.max,
                              f[0].max.mean, f[1].max.mean});
      }
    }
    table.caption =
        "Beyond the paper (docs/reproduction/song.md): the Table 3 (song_straight_walls; FUKF "
        "song_straight_clustered's layout) and Table 4 (song_pattern1..7) drives, " +
        seeds_text(seeds) +
        ", same starts (truth, GPS-like sigma) and scoring; 'on' adds the velocity component "
        "perpendicular to the heading = 0 (sigma 0.2 m/s) to every wheel update of Fusion-EKF, "
        "DR and FUKF's wheel + compass local filter.";
    out.tables.push_back(std::move(table));
  };
  return e;
}

}  // namespace tagnav::repro::song
