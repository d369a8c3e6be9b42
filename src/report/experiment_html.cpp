// report.html of an experiment. Figures are plotly charts for the same reason as the run report
// (html_report.cpp): one file that opens offline and lets the reader zoom into a curve and
// read exact values, which a static SVG cannot. Colours and markers match the gnuplot SVGs.
#include "experiment_html.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>

#include "embedded_assets.hpp"
#include "figure_style.hpp"
#include "text_format.hpp"

namespace tagnav::report::detail {
namespace {

using nlohmann::json;

// NaN (and values a log axis cannot show) become null, which plotly draws as a gap.
json point_value(double value, bool log_axis) {
  if (!std::isfinite(value) || (log_axis && value <= 0)) return nullptr;
  return value;
}

json series_trace(const Figure& figure, std::size_t index, const Marker& marker) {
  const Series& series = figure.series[index];
  const std::string colour(series_colour(index));
  json x = json::array(), y = json::array();
  for (std::size_t i = 0; i < series.x.size(); ++i) {
    x.push_back(point_value(series.x[i], figure.log_x));
    y.push_back(point_value(series.y[i], figure.log_y));
  }
  const char* mode = series.style == Series::Style::kLines    ? "lines"
                     : series.style == Series::Style::kPoints ? "markers"
                                                              : "lines+markers";
  json trace = {
      {"type", "scatter"},
      {"mode", mode},
      {"name", legend_name(series)},
      {"x", x},
      {"y", y},
      {"connectgaps", false},
      {"line", {{"color", colour}, {"width", 2}, {"dash", series.published ? "dash" : "solid"}}},
      {"marker", {{"color", colour}, {"symbol", std::string(marker.plotly_symbol)}, {"size", 7}}}};
  if (!series.y_low.empty()) {
    // Error bars as distances from y (plotly's form); a missing bound is a zero-length arm.
    json plus = json::array(), minus = json::array();
    for (std::size_t i = 0; i < series.y.size(); ++i) {
      const double y_i = series.y[i];
      const bool has_y = std::isfinite(y_i);
      plus.push_back(has_y && std::isfinite(series.y_high[i]) ? series.y_high[i] - y_i : 0.0);
      minus.push_back(has_y && std::isfinite(series.y_low[i]) ? y_i - series.y_low[i] : 0.0);
    }
    trace["error_y"] = {{"type", "data"},      {"symmetric", false}, {"array", plus},
                        {"arrayminus", minus}, {"color", colour},    {"thickness", 1.5}};
  }
  return trace;
}

json figure_json(const Figure& figure) {
  json data = json::array();
  std::size_t published_index = 0, measured_index = 0;
  for (std::size_t s = 0; s < figure.series.size(); ++s) {
    const bool published = figure.series[s].published;
    data.push_back(series_trace(
        figure, s, series_marker(published ? published_index++ : measured_index++, published)));
  }
  const json layout = {
      {"title", {{"text", figure.title}}},
      {"xaxis", {{"title", {{"text", figure.x_label}}}, {"type", figure.log_x ? "log" : "linear"}}},
      {"yaxis", {{"title", {{"text", figure.y_label}}}, {"type", figure.log_y ? "log" : "linear"}}},
      {"height", 500},
      {"legend", {{"orientation", "h"}, {"y", -0.2}}}};
  return {{"data", data}, {"layout", layout}};
}

void write_table(const Table& table, std::ostream& out) {
  out << "<h3>" << escape_html(table.title.empty() ? table.id : table.title) << "</h3>\n"
      << "<table class=\"data\" id=\"table-" << table.id << "\">\n<thead><tr>";
  for (const auto& column : table.columns) out << "<th>" << escape_html(column) << "</th>";
  out << "</tr></thead>\n<tbody>\n";
  for (const auto& row : table.rows) {
    out << "<tr>";
    for (const auto& cell : row) {
      if (const auto* number = std::get_if<double>(&cell)) {
        out << "<td class=\"num\">" << escape_html(fixed_double(*number, table.precision))
            << "</td>";
      } else {
        out << "<td>" << escape_html(std::get<std::string>(cell)) << "</td>";
      }
    }
    out << "</tr>\n";
  }
  out << "</tbody></table>\n";
  if (!table.caption.empty())
    out << "<div class=\"caption\">" << escape_html(table.caption) << "</div>\n";
}

}  // namespace

void write_experiment_html(const ExperimentReport& report, std::ostream& out) {
  out << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>"
      << escape_html(report.title) << "</title>\n<style>\n"
      << "body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1200px;color:#222;"
         "font-size:14px}"
         "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;"
         "padding:4px 8px;text-align:left}th{background:#f3f3f3}td.num{text-align:right}"
         // Summary and captions are Markdown; shown as written, line breaks kept.
         ".md,.caption{white-space:pre-wrap}.caption{color:#444;margin:0.3em 0 1.5em}"
         ".msg{background:#fff6d5;border-left:4px solid #e0b000;padding:6px 10px;margin:4px 0}"
         ".fig{border:1px solid #eee;margin:1em 0 0.3em}\n</style>\n"
      << "<script>" << plotly_js() << "</script>\n</head><body>\n";
  out << "<h1>" << escape_html(report.title) << "</h1>\n";
  if (!report.summary.empty())
    out << "<div class=\"md\">" << escape_html(report.summary) << "</div>\n";
  for (const auto& message : report.messages)
    out << "<div class=\"msg\">" << escape_html(message) << "</div>\n";

  if (!report.tables.empty()) out << "<h2>Tables</h2>\n";
  for (const auto& table : report.tables) write_table(table, out);

  json figures = json::object();
  if (!report.figures.empty()) out << "<h2>Figures</h2>\n";
  for (const auto& figure : report.figures) {
    out << "<div class=\"fig\" id=\"fig-" << figure.id << "\"></div>\n";
    if (!figure.caption.empty())
      out << "<div class=\"caption\">" << escape_html(figure.caption) << "</div>\n";
    figures[figure.id] = figure_json(figure);
  }
  out << "<script>\nconst tagnavFigures = " << script_safe(figures) << ";\n"
      << "for (const [id, fig] of Object.entries(tagnavFigures)) {\n"
         "  Plotly.newPlot('fig-' + id, fig.data, fig.layout, {responsive: true});\n"
         "}\n</script>\n</body></html>\n";
}

}  // namespace tagnav::report::detail
