#include "tagnav/report/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string_view>

#include "embedded_assets.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/geo/road.hpp"
#include "text_format.hpp"

namespace tagnav::report {
namespace {

using detail::escape_html;
using detail::script_safe;
using nlohmann::json;

// Coordinates are written rounded to the millimetre: well below any error shown, and it keeps
// hour-long drives to a few MB.
double round_mm(double value) { return std::round(value * 1000.0) / 1000.0; }

json xy_trace(const std::string& name, const std::vector<double>& x, const std::vector<double>& y,
              const std::string& mode) {
  return json{{"type", "scattergl"}, {"mode", mode}, {"name", name}, {"x", x}, {"y", y}};
}

json road_traces(const io::Dataset& dataset, std::vector<std::string>& messages) {
  json traces = json::array();
  if (!dataset.meta.road) {
    messages.emplace_back(
        "The dataset declares no road geometry: the map shows tags and trajectories only.");
    return traces;
  }
  const geo::Road road(*dataset.meta.road);
  const double length = road.length_m();
  const int samples = std::clamp(static_cast<int>(length / 0.5), 2, 20000);
  for (int boundary = 0; boundary <= road.lane_count(); ++boundary) {
    std::vector<double> x, y;
    const double offset = road.boundary_offset_m(boundary);
    for (int i = 0; i <= samples; ++i) {
      const auto p = road.point_at(length * i / samples, offset);
      x.push_back(round_mm(p.x()));
      y.push_back(round_mm(p.y()));
    }
    const bool edge = boundary == 0 || boundary == road.lane_count();
    json trace = xy_trace(edge ? "road edge" : "lane boundary", x, y, "lines");
    trace["line"] = {{"color", edge ? "#444" : "#aaa"},
                     {"width", edge ? 2 : 1},
                     {"dash", edge ? "solid" : "dash"}};
    trace["legendgroup"] = edge ? "edge" : "lane";
    trace["showlegend"] = boundary <= 1;
    trace["hoverinfo"] = "skip";
    traces.push_back(trace);
  }
  return traces;
}

json tag_trace(const io::Dataset& dataset) {
  std::vector<double> x, y;
  std::vector<std::string> text;
  for (const auto& tag : dataset.tags.tags()) {
    x.push_back(round_mm(tag.position_enu.x()));
    y.push_back(round_mm(tag.position_enu.y()));
    text.push_back("tag " + std::to_string(tag.id));
  }
  json trace = xy_trace("tags", x, y, "markers");
  trace["text"] = text;
  trace["marker"] = {{"size", 5}, {"color", "#d62728"}, {"symbol", "diamond"}};
  return trace;
}

// Received RFID packets per second (all antennas), the quantity of T Fig. 7-8.
json signals_trace(const io::Dataset& dataset) {
  std::map<long, int> per_second;
  for (const auto& record : dataset.rfid) ++per_second[static_cast<long>(std::floor(record.t))];
  std::vector<double> t, count;
  for (const auto& [second, n] : per_second) {
    t.push_back(static_cast<double>(second));
    count.push_back(n);
  }
  json trace = json{{"type", "bar"}, {"name", "received packets / s"}, {"x", t}, {"y", count}};
  return trace;
}

// plotly.js 3 draws only {text: ...} titles (the string shorthand of v1/v2 is ignored).
json title(const std::string& text) { return json{{"text", text}}; }

json axis(const std::string& text) { return json{{"title", title(text)}}; }

// The PCRB beside the error curves: filtering (what an on-car estimator could know) and
// smoothing (the whole drive), both 1-sigma horizontal.
void add_bound_traces(const bound::BoundResult& bound, const std::string& source,
                      json& error_traces) {
  std::vector<double> t, filtering, smoothing;
  for (const auto& epoch : bound.epochs) {
    t.push_back(epoch.t);
    filtering.push_back(round_mm(std::max(epoch.horizontal_m, 1e-3)));
    smoothing.push_back(round_mm(std::max(epoch.smooth_horizontal_m, 1e-3)));
  }
  const std::string suffix = source.empty() ? "" : " (" + source + ")";
  json f = xy_trace("PCRB filtering, 1-sigma" + suffix, t, filtering, "lines");
  f["line"] = {{"color", "#555"}, {"width", 2}, {"dash", "dash"}};
  f["legendgroup"] = "bound";
  json sm = xy_trace("PCRB smoothing, 1-sigma" + suffix, t, smoothing, "lines");
  sm["line"] = {{"color", "#999"}, {"width", 2}, {"dash", "dot"}};
  sm["legendgroup"] = "bound";
  error_traces.push_back(f);
  error_traces.push_back(sm);
}

std::string format_cell(double value) {
  if (!std::isfinite(value)) return "&ndash;";
  char buffer[32];
  const double magnitude = std::abs(value);
  std::snprintf(buffer, sizeof buffer,
                magnitude >= 100 ? "%.1f"
                : magnitude >= 1 ? "%.3f"
                                 : "%.4f",
                value);
  return buffer;
}

}  // namespace

void write_html_report(const ReportInput& input, std::ostream& out) {
  TAGNAV_CHECK(input.dataset != nullptr, "write_html_report needs a dataset");
  const io::Dataset& dataset = *input.dataset;
  std::vector<std::string> messages = input.messages;

  // --- map
  json map_traces = road_traces(dataset, messages);
  map_traces.push_back(tag_trace(dataset));
  if (!dataset.groundtruth.empty()) {
    std::vector<double> x, y;
    for (const auto& gt : dataset.groundtruth) {
      x.push_back(round_mm(gt.position.x()));
      y.push_back(round_mm(gt.position.y()));
    }
    json truth = xy_trace("ground truth", x, y, "lines");
    truth["line"] = {{"color", "black"}, {"width", 2}};
    map_traces.push_back(truth);
  } else {
    messages.emplace_back(
        "The dataset has no groundtruth.csv: errors, CDF and lane rate cannot be shown.");
  }

  // The map opens on the road, tags and truth: a diverged method must not shrink them to a dot.
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  auto extend = [&](double x, double y) {
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  };
  for (const auto& tag : dataset.tags.tags()) extend(tag.position_enu.x(), tag.position_enu.y());
  for (const auto& gt : dataset.groundtruth) extend(gt.position.x(), gt.position.y());
  if (dataset.meta.road) {
    for (const auto& p : dataset.meta.road->centreline) extend(p.x(), p.y());
  }
  const bool has_extent = min_x <= max_x;
  const double margin = has_extent ? 0.05 * std::max(max_x - min_x, max_y - min_y) + 5.0 : 0.0;

  json error_traces = json::array(), cdf_traces = json::array(), lane_traces = json::array();
  json lane_prob_traces = json::array(), nees_traces = json::array();
  if (!dataset.groundtruth.empty()) {
    std::vector<double> t, lane;
    for (const auto& gt : dataset.groundtruth) {
      t.push_back(gt.t);
      lane.push_back(gt.lane);
    }
    json truth = xy_trace("true lane", t, lane, "lines");
    truth["line"] = {{"color", "black"}, {"width", 3}, {"shape", "hv"}};
    lane_traces.push_back(truth);
  }
  for (const auto& method : input.methods) {
    if (method.estimates.empty()) continue;
    std::vector<double> x, y, t, lane;
    for (const auto& estimate : method.estimates) {
      x.push_back(round_mm(estimate.position.x()));
      y.push_back(round_mm(estimate.position.y()));
      t.push_back(estimate.t);
      lane.push_back(estimate.lane);
    }
    json trajectory = xy_trace(method.name, x, y, "lines+markers");
    trajectory["marker"] = {{"size", 3}};
    trajectory["legendgroup"] = method.name;
    map_traces.push_back(trajectory);
    json lanes = xy_trace(method.name, t, lane, "markers");
    lanes["marker"] = {{"size", 4}};
    lane_traces.push_back(lanes);
    // Lane probabilities (tight's lane HMM, issue 14 item 5; T's recognition gives 0/1): the
    // confidence of the reported lane, only for methods that report one.
    std::vector<double> t_lane, lane_prob;
    for (const auto& estimate : method.estimates) {
      if (estimate.lane < 0) continue;
      t_lane.push_back(estimate.t);
      lane_prob.push_back(std::round(estimate.lane_prob * 1e4) / 1e4);
    }
    if (!t_lane.empty())
      lane_prob_traces.push_back(xy_trace(method.name, t_lane, lane_prob, "lines"));
    std::vector<double> t_nees, nees;
    for (std::size_t i = 0; i < method.nees.size() && i < method.error_time_s.size(); ++i) {
      if (!std::isfinite(method.nees[i])) continue;
      t_nees.push_back(method.error_time_s[i]);
      nees.push_back(std::max(method.nees[i], 1e-4));  // log axis: 0 would vanish
    }
    if (!t_nees.empty()) nees_traces.push_back(xy_trace(method.name, t_nees, nees, "markers"));
    if (!method.error_m.empty()) {
      std::vector<double> error(method.error_m.size());
      std::transform(method.error_m.begin(), method.error_m.end(), error.begin(), round_mm);
      error_traces.push_back(xy_trace(method.name, method.error_time_s, error, "lines+markers"));
      std::vector<double> sorted = error, share(error.size());
      std::sort(sorted.begin(), sorted.end());
      for (std::size_t i = 0; i < sorted.size(); ++i)
        share[i] = static_cast<double>(i + 1) / sorted.size();
      json cdf = xy_trace(method.name, sorted, share, "lines");
      cdf["line"] = {{"shape", "hv"}};
      cdf_traces.push_back(cdf);
    }
  }

  if (!nees_traces.empty()) {
    // The chi-square(2) 95 % quantile: an honest covariance keeps 95 % of the points below.
    const double t0 = dataset.groundtruth.empty() ? 0.0 : dataset.groundtruth.front().t;
    const double t1 = dataset.groundtruth.empty() ? 1.0 : dataset.groundtruth.back().t;
    json limit =
        xy_trace("95 % ellipse (NEES 5.99)", {t0, t1}, {eval::kNees95, eval::kNees95}, "lines");
    limit["line"] = {{"color", "black"}, {"dash", "dash"}};
    nees_traces.push_back(limit);
  }

  if (input.bound != nullptr && !input.bound->epochs.empty()) {
    add_bound_traces(*input.bound, input.bound_source, error_traces);
  }

  // Equal x/y scale on the map: y is anchored to x (1 m = 1 m on screen); plotly widens the
  // range of the shorter side to fill the plot instead of stretching it.
  json map_layout = {{"title", title("Road, tags and trajectories (ENU)")},
                     {"xaxis", {{"title", title("east [m]")}, {"constrain", "range"}}},
                     {"yaxis",
                      {{"title", title("north [m]")},
                       {"scaleanchor", "x"},
                       {"scaleratio", 1},
                       {"constrain", "range"}}},
                     {"height", 600},
                     // Below the x axis title, not over it.
                     {"legend", {{"orientation", "h"}, {"y", -0.18}, {"yanchor", "top"}}}};
  if (has_extent) {
    map_layout["xaxis"]["range"] = {min_x - margin, max_x + margin};
    map_layout["yaxis"]["range"] = {min_y - margin, max_y + margin};
  }
  const json figures = {
      {"map", {{"data", map_traces}, {"layout", map_layout}}},
      {"error",
       {{"data", error_traces},
        {"layout",
         {{"title", title(input.bound != nullptr ? "Horizontal position error over time, with the "
                                                   "posterior Cramer-Rao bound"
                                                 : "Horizontal position error over time")},
          {"xaxis", axis("time t [s]")},
          {"yaxis", {{"title", title("horizontal error [m] (log scale)")}, {"type", "log"}}}}}}},
      {"cdf",
       {{"data", cdf_traces},
        {"layout",
         {{"title", title("Cumulative distribution of the horizontal error")},
          {"xaxis", {{"title", title("horizontal error [m] (log scale)")}, {"type", "log"}}},
          {"yaxis", {{"title", title("share of epochs [-]")}, {"range", {0, 1}}}}}}}},
      {"lane",
       {{"data", lane_traces},
        {"layout",
         {{"title", title("Lane over time (0 = rightmost)")},
          {"xaxis", axis("time t [s]")},
          {"yaxis", {{"title", title("lane index [-]")}, {"dtick", 1}}}}}}},
      {"lanep",
       {{"data", lane_prob_traces},
        {"layout",
         {{"title", title("Probability of the reported lane over time")},
          {"xaxis", axis("time t [s]")},
          {"yaxis", {{"title", title("lane probability [-]")}, {"range", {0, 1.02}}}}}}}},
      {"consistency",
       {{"data", nees_traces},
        {"layout",
         {{"title", title("Consistency: NEES of the reported horizontal covariance (expected 2; "
                          "95 % of epochs below 5.99 when honest)")},
          {"xaxis", axis("time t [s]")},
          {"yaxis", {{"title", title("NEES [-] (log scale)")}, {"type", "log"}}}}}}},
      {"signals",
       {{"data", json::array({signals_trace(dataset)})},
        {"layout",
         {{"title", title("Received RFID packets per second (all antennas)")},
          {"xaxis", axis("time t [s]")},
          {"yaxis", axis("received packets [1/s]")}}}}}};

  // --- summary table
  std::vector<std::string> columns;
  for (const auto& method : input.methods) {
    for (const auto& [label, value] : method.summary) {
      if (std::find(columns.begin(), columns.end(), label) == columns.end())
        columns.push_back(label);
    }
  }

  out << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>"
      << escape_html(input.title) << "</title>\n<style>\n"
      << "body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1500px;color:#222;font-size:"
         "14px}"
         "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 8px;"
         "text-align:right}th{background:#f3f3f3}td:first-child{text-align:left}"
         ".msg{background:#fff6d5;border-left:4px solid #e0b000;padding:6px 10px;margin:4px 0}"
         ".fig{border:1px solid #eee;margin:1em 0}\n</style>\n"
      << "<script>" << detail::plotly_js() << "</script>\n</head><body>\n";
  out << "<h1>" << escape_html(input.title) << "</h1>\n";
  if (!input.subtitle.empty()) out << "<p>" << escape_html(input.subtitle) << "</p>\n";
  for (const auto& message : messages)
    out << "<div class=\"msg\">" << escape_html(message) << "</div>\n";

  out << "<h2>Summary</h2>\n<table id=\"summary\"><tr><th>method</th>";
  for (const auto& column : columns) out << "<th>" << escape_html(column) << "</th>";
  out << "</tr>\n";
  for (const auto& method : input.methods) {
    out << "<tr><td>" << escape_html(method.name) << "</td>";
    for (const auto& column : columns) {
      const auto it = std::find_if(method.summary.begin(), method.summary.end(),
                                   [&](const auto& cell) { return cell.first == column; });
      out << "<td>"
          << (it == method.summary.end() ? std::string("&ndash;") : format_cell(it->second))
          << "</td>";
    }
    out << "</tr>\n";
  }
  out << "</table>\n";
  // Per-method notes (rejections, epochs without fix) folded, one block per method.
  for (const auto& method : input.methods) {
    if (method.messages.empty()) continue;
    out << "<details class=\"msg\"><summary>" << escape_html(method.name) << ": "
        << escape_html(method.messages.front())
        << (method.messages.size() > 1
                ? " (+" + std::to_string(method.messages.size() - 1) + " more)"
                : "")
        << "</summary><ul>";
    for (const auto& message : method.messages) out << "<li>" << escape_html(message) << "</li>";
    out << "</ul></details>\n";
  }
  for (const char* id : {"map", "error", "cdf", "lane", "lanep", "consistency", "signals"}) {
    out << "<div class=\"fig\" id=\"fig-" << id << "\"></div>\n";
  }
  out << "<script>\nconst tagnavFigures = " << script_safe(figures) << ";\n"
      << "for (const [id, fig] of Object.entries(tagnavFigures)) {\n"
         "  Plotly.newPlot('fig-' + id, fig.data, fig.layout, {responsive: true});\n"
         "}\n</script>\n</body></html>\n";
}

void write_html_report_file(const ReportInput& input, const std::string& path) {
  std::ofstream file(path, std::ios::binary);
  if (!file) throw Error(path, 0, "", "cannot open for writing");
  write_html_report(input, file);
  file.flush();
  if (!file) throw Error(path, 0, "", "write failed");
}

}  // namespace tagnav::report
