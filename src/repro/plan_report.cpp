// The outputs of `tagnav plan` (repro/plan.hpp): README.md with the Pareto front and the
// answer, plan.csv with every candidate, plan.html with the front plotted.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "benchmark_drive.hpp"
#include "tagnav/repro/plan.hpp"

namespace tagnav::repro {
namespace {

namespace fs = std::filesystem;

std::string describe(const PlanCandidate& c) {
  char text[160];
  std::snprintf(text, sizeof text, "%s every %g m, %d antenna%s, T_tx %g s, power %+g dB",
                to_string(c.layout).c_str(), c.spacing_m, c.antennas, c.antennas == 1 ? "" : "s",
                c.tx_interval_s, c.tag_power_db);
  return text;
}

std::vector<std::string> columns() {
  return {"spacing [m]",
          "layout",
          "antennas",
          "T_tx [s]",
          "power [dB]",
          "tags/km",
          "install [$/km]",
          "maintenance [$/km/yr]",
          "total [$/km]",
          "bound cross σ [m]",
          "bound lateral p95 [m]",
          "pareto",
          "best method",
          "RMS [m]",
          "lateral p95 [m]",
          "lane rate"};
}

std::vector<report::Cell> cells(const PlanRow& r) {
  const PlanCandidate& c = r.candidate;
  return {c.spacing_m,
          to_string(c.layout),
          static_cast<double>(c.antennas),
          c.tx_interval_s,
          c.tag_power_db,
          r.cost.tags_per_km,
          r.cost.install_usd_per_km,
          r.cost.maintenance_usd_per_km_year,
          r.cost.total_usd_per_km,
          r.bound_cross_m,
          r.bound_lateral_p95_m,
          std::string(r.pareto ? "yes" : ""),
          r.simulated ? r.best_method : std::string(""),
          r.simulated ? r.best_rms_m : std::nan(""),
          r.simulated ? r.best_lateral_p95_m : std::nan(""),
          r.simulated ? r.best_lane_rate : std::nan("")};
}

report::Figure front_figure(const PlanResult& result, const std::vector<std::size_t>& front) {
  report::Figure figure;
  figure.id = "plan_pareto";
  figure.title = "Cross-track 95 % against cost per km (Pareto front)";
  figure.x_label = "cost per km over " +
                   std::to_string(static_cast<int>(result.spec.cost.horizon_years)) +
                   " years (installation + maintenance) [$]";
  figure.y_label = "cross-track 95 % [m]";
  figure.log_x = true;
  figure.log_y = true;
  report::Series all{"every candidate (bound: 1.96 x cross-track PCRB)",
                     {},
                     {},
                     {},
                     {},
                     report::Series::Style::kPoints,
                     false};
  report::Series pareto{
      "Pareto front (bound)", {}, {}, {}, {}, report::Series::Style::kLinesPoints, false};
  report::Series simulated{"front, best method simulated (lateral p95)",
                           {},
                           {},
                           {},
                           {},
                           report::Series::Style::kPoints,
                           false};
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const auto& row : result.rows) {
    if (!std::isfinite(row.bound_lateral_p95_m) || !std::isfinite(row.cost.total_usd_per_km) ||
        row.cost.total_usd_per_km <= 0.0)
      continue;
    all.x.push_back(row.cost.total_usd_per_km);
    all.y.push_back(row.bound_lateral_p95_m);
    lo = std::min(lo, row.cost.total_usd_per_km);
    hi = std::max(hi, row.cost.total_usd_per_km);
  }
  for (const auto i : front) {
    const PlanRow& row = result.rows[i];
    if (row.cost.total_usd_per_km <= 0.0) continue;
    pareto.x.push_back(row.cost.total_usd_per_km);
    pareto.y.push_back(row.bound_lateral_p95_m);
    if (row.simulated && std::isfinite(row.best_lateral_p95_m)) {
      simulated.x.push_back(row.cost.total_usd_per_km);
      simulated.y.push_back(row.best_lateral_p95_m);
    }
  }
  figure.series = {all, pareto, simulated};
  if (hi > 0.0) {
    figure.series.push_back(
        {"target",
         {lo, hi},
         {result.options.target_lateral_p95_m, result.options.target_lateral_p95_m},
         {},
         {},
         report::Series::Style::kLines,
         false});
  }
  figure.caption =
      "Each point is one candidate layout: its cost per km (T §VI's model) and its cross-track "
      "95 % from the posterior Cramér-Rao bound (1.96 σ, the best any estimator could do). The "
      "front's candidates were also simulated with every method; the best one's measured "
      "lateral 95 % is drawn beside the bound.";
  return figure;
}

}  // namespace

std::vector<fs::path> write_plan_outputs(const PlanResult& result, const fs::path& dir) {
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < result.rows.size(); ++i) {
    if (result.rows[i].pareto) front.push_back(i);
  }
  std::sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    return result.rows[a].cost.total_usd_per_km < result.rows[b].cost.total_usd_per_km;
  });

  report::ExperimentReport out;
  out.title = "tagnav plan: " + result.spec.source;
  char head[512];
  std::snprintf(
      head, sizeof head,
      "%zu candidates (spacing x layout x antennas x transmit interval x tag power), "
      "profile %s, %g km/h, a %g m stretch simulated per candidate (seed %llu); "
      "%zu on the Pareto front, %zu of them simulated with the methods; %.1f s wall "
      "time. Target: cross-track 95 %% <= %g m.",
      result.rows.size(), result.spec.profile.c_str(), result.spec.speed_kmh, result.spec.segment_m,
      static_cast<unsigned long long>(result.spec.seed), front.size(),
      static_cast<std::size_t>(std::count_if(result.rows.begin(), result.rows.end(),
                                             [](const PlanRow& r) { return r.simulated; })),
      result.wall_time_s, result.options.target_lateral_p95_m);
  out.summary = head;
  auto answer = [&](long index, const char* by, bool simulated) {
    if (index < 0) {
      return std::string("No candidate reaches the target ") + by + ".";
    }
    const PlanRow& r = result.rows[static_cast<std::size_t>(index)];
    char measured[160] = "";
    if (simulated) {
      std::snprintf(measured, sizeof measured,
                    ", simulated %s lateral 95 %% %.2f m, lane rate %.2f", r.best_method.c_str(),
                    r.best_lateral_p95_m, r.best_lane_rate);
    }
    char text[512];
    std::snprintf(text, sizeof text,
                  "Cheapest layout reaching the target %s: %s — %.0f tags/km, %.0f $/km "
                  "installed + %.0f $/km/year, %.0f $/km over the horizon; bound cross-track "
                  "95 %% %.2f m%s.",
                  by, describe(r.candidate).c_str(), r.cost.tags_per_km, r.cost.install_usd_per_km,
                  r.cost.maintenance_usd_per_km_year, r.cost.total_usd_per_km,
                  r.bound_lateral_p95_m, measured);
    return std::string(text);
  };
  out.summary += "\n\n**" + answer(result.cheapest_by_bound, "by the bound", false) + "**\n\n**" +
                 answer(result.cheapest_by_simulation, "by simulation (best method)", true) +
                 "**\n\nThe bound is what any estimator could reach; the simulated figure is "
                 "what today's best method does (docs/planning.md).";

  report::Table table;
  table.id = "plan_front";
  table.title = "Pareto front, cheapest first";
  table.columns = columns();
  for (const auto i : front) table.rows.push_back(cells(result.rows[i]));
  table.caption =
      "Cost per km with T §VI's model (docs/planning.md); bound = RMS over the drive "
      "(after the first 3 s) of the filtering cross-track PCRB, lateral p95 = 1.96 "
      "σ; simulated columns: the best of the methods on one seed.";
  out.tables.push_back(table);
  out.figures.push_back(front_figure(result, front));

  std::vector<fs::path> files = detail::write_outputs_as(out, dir, "plan.html", nullptr);
  report::Table every;
  every.id = "plan";
  every.title = "Every candidate";
  every.columns = columns();
  every.precision = 6;
  for (const auto& row : result.rows) every.rows.push_back(cells(row));
  report::validate(every);
  std::ostringstream csv;
  report::write_table_csv(every, csv);
  detail::write_text_file(dir / "plan.csv", csv.str());
  files.push_back(dir / "plan.csv");
  return files;
}

}  // namespace tagnav::repro
