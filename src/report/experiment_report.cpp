// write_experiment_outputs: the directory `tagnav reproduce` leaves behind. README.md reads on
// any Git host, tables/ and figures/ hold the numbers as CSV for re-plotting and the figures as
// SVG for papers, and report.html shows everything interactively in one offline file.
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <system_error>

#include "experiment_html.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "text_format.hpp"

namespace tagnav::report {
namespace {

namespace fs = std::filesystem;

void write_file(const fs::path& path, const std::string& content, ExperimentOutputs& outputs) {
  std::ofstream file(path, std::ios::binary);
  if (!file) throw Error(path.string(), 0, "", "cannot open for writing");
  file << content;
  file.flush();
  if (!file) throw Error(path.string(), 0, "", "write failed");
  outputs.files.push_back(path);
}

void make_directory(const fs::path& path) {
  std::error_code error;
  fs::create_directories(path, error);
  if (error) throw Error(path.string(), 0, "", "cannot create directory: " + error.message());
}

// Image alt text ends at the first unescaped ']'.
std::string image_text(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '[' || c == ']') out += '\\';
    out += c;
  }
  return out;
}

template <typename Item>
void check_unique_ids(const std::vector<Item>& items, const char* kind) {
  std::set<std::string> ids;
  for (const auto& item : items) {
    TAGNAV_CHECK(ids.insert(item.id).second,
                 std::string("two ") + kind + "s have the id '" + item.id + "' (same file name)");
  }
}

}  // namespace

ExperimentOutputs write_experiment_outputs(const ExperimentReport& report,
                                           const std::filesystem::path& dir) {
  // Everything is checked before the first file is written: no half-written directory.
  for (const auto& table : report.tables) validate(table);
  for (const auto& figure : report.figures) validate(figure);
  check_unique_ids(report.tables, "table");
  check_unique_ids(report.figures, "figure");

  ExperimentOutputs outputs;
  make_directory(dir);
  if (!report.tables.empty()) make_directory(dir / "tables");
  if (!report.figures.empty()) make_directory(dir / "figures");

  std::ostringstream readme;
  readme << "# " << detail::markdown_inline(report.title) << "\n\n";
  if (!report.summary.empty()) readme << report.summary << "\n\n";
  if (!report.messages.empty()) {
    readme << "## Findings and warnings\n\n";
    for (const auto& message : report.messages)
      readme << "- " << detail::markdown_inline(message) << '\n';
    readme << '\n';
  }
  readme << "Every table and figure, interactive: [report.html](report.html).\n\n";

  if (!report.tables.empty()) readme << "## Tables\n\n";
  for (const auto& table : report.tables) {
    std::ostringstream markdown, csv;
    write_table_markdown(table, markdown);
    write_table_csv(table, csv);
    write_file(dir / "tables" / (table.id + ".md"), markdown.str(), outputs);
    write_file(dir / "tables" / (table.id + ".csv"), csv.str(), outputs);
    readme << markdown.str() << "\nData: [tables/" << table.id << ".csv](tables/" << table.id
           << ".csv)\n\n";
  }

  // A missing gnuplot costs the SVGs only: the CSVs and report.html still show every figure.
  const bool gnuplot = svg_figures_available();
  outputs.svg_written = gnuplot;
  if (!report.figures.empty()) {
    readme << "## Figures\n\n";
    if (!gnuplot) {
      const std::string note =
          "SVG figures were not drawn: gnuplot was not found on PATH (Debian package "
          "gnuplot-nox). The data are in figures/*.csv and report.html shows every figure.";
      readme << "> " << note << "\n\n";
      outputs.messages.push_back(note);
    }
  }
  for (const auto& figure : report.figures) {
    std::ostringstream csv;
    write_figure_csv(figure, csv);
    write_file(dir / "figures" / (figure.id + ".csv"), csv.str(), outputs);
    bool drawn = false;
    if (gnuplot) {
      const fs::path svg = dir / "figures" / (figure.id + ".svg");
      try {
        write_figure_svg(figure, svg);
        outputs.files.push_back(svg);
        drawn = true;
      } catch (const Error& error) {
        // One figure gnuplot cannot draw must not lose the whole run's other outputs.
        outputs.svg_written = false;
        outputs.messages.push_back(std::string("figure '") + figure.id + "': " + error.what());
      }
    }
    const std::string title =
        detail::markdown_inline(figure.title.empty() ? figure.id : figure.title);
    readme << "### " << title << "\n\n";
    if (drawn) {
      readme << "![" << image_text(title) << "](figures/" << figure.id << ".svg)\n\n";
    } else if (gnuplot) {
      readme << "> The SVG of this figure could not be drawn: " << outputs.messages.back()
             << "\n\n";
    }
    if (!figure.caption.empty()) readme << figure.caption << "\n\n";
    readme << "Data: [figures/" << figure.id << ".csv](figures/" << figure.id << ".csv)\n\n";
  }
  write_file(dir / "README.md", readme.str(), outputs);

  std::ostringstream html;
  detail::write_experiment_html(report, html);
  write_file(dir / "report.html", html.str(), outputs);
  return outputs;
}

}  // namespace tagnav::report
