#pragma once
// Internal to tagnav_repro (benchmark.cpp, plan.cpp): one simulated drive of the benchmark
// protocol (simulate, survey, bound, scoring window) and one method run on it, scored.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/io/dataset.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/benchmark.hpp"
#include "tagnav/repro/site_survey.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::repro::detail {

// One simulated drive, shared read-only by the method jobs of phase 2.
struct Drive {
  std::string preset;
  std::uint64_t seed = 0;
  io::Dataset dataset;
  std::optional<SiteSurvey> survey;
  std::pair<double, double> window{0.0, 0.0};  ///< scoring window [s]
  double duration_s = 0.0;
  /// RMS over the window of the filtering PCRB, horizontal and cross-track [m] (NaN: none).
  double bound_m = std::numeric_limits<double>::quiet_NaN();
  double bound_cross_m = std::numeric_limits<double>::quiet_NaN();
  std::string bound_error;  ///< why there is no bound ("" = there is one, or not asked)
};

/// Simulates `scenario` with `seed` (`label` names it in the results), surveys its site
/// when `survey`, computes its PCRB when `bound` (an unusable bound leaves NaN and a message).
[[nodiscard]] Drive simulate_drive(const sim::Scenario& scenario, const std::string& label,
                                   std::uint64_t seed, bool survey, bool bound);

/// Runs `method` on the drive with the protocol's configuration (with `user`'s options
/// merged over it when given) and scores it in the window.
[[nodiscard]] BenchmarkRun run_one(const Drive& drive, const std::string& method,
                                   const MethodConfig* user = nullptr);

/// report::write_experiment_outputs into `dir`, with the interactive page named
/// `html_name` (README.md links it) instead of report.html; returns the files written.
std::vector<std::filesystem::path> write_outputs_as(const report::ExperimentReport& report,
                                                    const std::filesystem::path& dir,
                                                    const std::string& html_name,
                                                    std::vector<std::string>* messages);
/// Writes `text` to `path`; throws tagnav::Error when it cannot.
void write_text_file(const std::filesystem::path& path, const std::string& text);

}  // namespace tagnav::repro::detail
