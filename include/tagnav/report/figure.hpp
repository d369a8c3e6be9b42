#pragma once
/// \file
/// Figures and tables of an experiment, independent of how they are drawn: `tagnav
/// reproduce` fills them, and the writers here turn them into SVG (gnuplot), plot-ready CSV,
/// Markdown and one self-contained HTML report (plotly.js, as the run report).

#include <filesystem>
#include <iosfwd>
#include <string>
#include <variant>
#include <vector>

namespace tagnav::report {

/// One curve or point set of a figure.
struct Series {
  enum class Style { kLines, kPoints, kLinesPoints };
  std::string name;       ///< legend entry, e.g. "tagnav, 8 antennas" or "T Fig. 6 (published)"
  std::vector<double> x;  ///< abscissae (same length as y)
  std::vector<double> y;  ///< ordinates; NaN = no value at that x (a gap, e.g. no fix)
  /// Optional spread over seeds, same length as y when given (drawn as error bars / band):
  /// y_low[i] <= y[i] <= y_high[i]. Empty = no spread.
  std::vector<double> y_low, y_high;
  Style style = Style::kLinesPoints;
  bool published = false;  ///< a paper's value (drawn dashed, marked "published")
};

/// A 2-D figure: one SVG, one CSV, one plot in the HTML report.
struct Figure {
  std::string id;                ///< file stem, [a-z0-9_-]+, e.g. "togashi_fig6_error_vs_spacing"
  std::string title;             ///< e.g. "T Fig. 6: error vs tag spacing, 8 antennas"
  std::string x_label, y_label;  ///< with units, e.g. "tag spacing [m]"
  /// Logarithmic axes; values <= 0 on a log axis cannot be drawn and show as gaps.
  bool log_x = false, log_y = false;
  std::vector<Series> series;
  std::string caption;  ///< what was run and how to read it (Markdown allowed)
};

/// A table cell: text, or a number shown with the table's precision (NaN shows "–").
using Cell = std::variant<std::string, double>;

/// A results table: one Markdown table, one CSV, one table in the HTML report.
struct Table {
  std::string id;     ///< file stem, [a-z0-9_-]+, e.g. "song_table3"
  std::string title;  ///< e.g. "S Table 3: straight tunnel"
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;  ///< each row has columns.size() cells
  int precision = 2;                    ///< decimals for numeric cells
  std::string caption;                  ///< Markdown allowed
};

/// Everything one `tagnav reproduce PAPER` run shows.
struct ExperimentReport {
  std::string title;    ///< e.g. "Togashi et al.: reproduction"
  std::string summary;  ///< Markdown: what was run (seeds, scenarios, profile), wall time
  std::vector<Table> tables;
  std::vector<Figure> figures;
  std::vector<std::string> messages;  ///< findings and warnings a reader must see
};

/// Checks ids, lengths and spreads; throws tagnav::InternalError naming what is wrong.
void validate(const Figure& figure);
void validate(const Table& table);

/// Table as GitHub Markdown (title as a `###` heading, caption below).
void write_table_markdown(const Table& table, std::ostream& out);
/// Table as CSV (header = columns; numbers at full precision, text quoted when needed).
void write_table_csv(const Table& table, std::ostream& out);
/// Figure data as long-format CSV: `series,x,y,y_low,y_high,published`.
void write_figure_csv(const Figure& figure, std::ostream& out);
/// Figure as SVG through gnuplot (`gnuplot` on PATH, Debian gnuplot-nox). Throws
/// tagnav::Error when gnuplot is missing or fails, with its message.
void write_figure_svg(const Figure& figure, const std::filesystem::path& path);
/// Whether write_figure_svg can work here (gnuplot found on PATH).
[[nodiscard]] bool svg_figures_available();

/// What write_experiment_outputs wrote.
struct ExperimentOutputs {
  std::vector<std::filesystem::path> files;
  bool svg_written = false;  ///< false when gnuplot was missing (a message says so)
  /// What the caller should show the user, e.g. that SVGs were skipped and why (the same
  /// lines are in README.md).
  std::vector<std::string> messages;
};

/// Writes into `dir` (created): README.md (summary, every table, links to figures,
/// messages), tables/ID.md + tables/ID.csv, figures/ID.csv + figures/ID.svg, and report.html
/// (self-contained: tables and interactive figures). Throws tagnav::Error on I/O failure.
ExperimentOutputs write_experiment_outputs(const ExperimentReport& report,
                                           const std::filesystem::path& dir);

}  // namespace tagnav::report
