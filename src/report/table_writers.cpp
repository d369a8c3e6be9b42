// Tables as GitHub Markdown (for README.md and tables/ID.md) and as CSV (tables/ID.csv), and a
// figure's data as long-format CSV (figures/ID.csv), the form plotting tools read directly.
#include <cmath>
#include <ostream>
#include <string>
#include <string_view>

#include "tagnav/report/figure.hpp"
#include "text_format.hpp"

namespace tagnav::report {
namespace {

std::string markdown_cell(const Cell& cell, int precision) {
  if (const auto* number = std::get_if<double>(&cell))
    return detail::fixed_double(*number, precision);
  return detail::markdown_inline(std::get<std::string>(cell));
}

// CSV keeps every digit (shortest round-trip text) so that it can be re-plotted or compared
// exactly; a missing value is an empty field, which pandas, R and gnuplot read as missing.
std::string csv_number(double value) {
  return std::isnan(value) ? std::string() : detail::shortest_double(value);
}

std::string csv_cell(const Cell& cell) {
  if (const auto* number = std::get_if<double>(&cell)) return csv_number(*number);
  return detail::csv_field(std::get<std::string>(cell));
}

}  // namespace

void write_table_markdown(const Table& table, std::ostream& out) {
  validate(table);
  out << "### " << detail::markdown_inline(table.title.empty() ? table.id : table.title) << "\n\n|";
  for (const auto& column : table.columns) out << ' ' << detail::markdown_inline(column) << " |";
  out << "\n|";
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    // Columns holding only numbers are right-aligned so that decimal points line up.
    bool numeric = !table.rows.empty();
    for (const auto& row : table.rows) numeric = numeric && std::holds_alternative<double>(row[c]);
    out << (numeric ? " ---: |" : " --- |");
  }
  out << '\n';
  for (const auto& row : table.rows) {
    out << '|';
    for (const auto& cell : row) out << ' ' << markdown_cell(cell, table.precision) << " |";
    out << '\n';
  }
  if (!table.caption.empty()) out << '\n' << table.caption << '\n';
}

void write_table_csv(const Table& table, std::ostream& out) {
  validate(table);
  for (std::size_t c = 0; c < table.columns.size(); ++c)
    out << (c ? "," : "") << detail::csv_field(table.columns[c]);
  out << '\n';
  for (const auto& row : table.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << csv_cell(row[c]);
    out << '\n';
  }
}

void write_figure_csv(const Figure& figure, std::ostream& out) {
  validate(figure);
  out << "series,x,y,y_low,y_high,published\n";
  for (const auto& series : figure.series) {
    const std::string name = detail::csv_field(series.name);
    const bool spread = !series.y_low.empty();
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      out << name << ',' << csv_number(series.x[i]) << ',' << csv_number(series.y[i]) << ','
          << (spread ? csv_number(series.y_low[i]) : "") << ','
          << (spread ? csv_number(series.y_high[i]) : "") << ',' << (series.published ? 1 : 0)
          << '\n';
    }
  }
}

}  // namespace tagnav::report
