#pragma once
/// \file
/// `tagnav reproduce togashi|song`: the papers' experiments (SPEC §5.2) run on simulated
/// drives over several seeds, with the published values beside ours. Each paper's runner
/// returns a report::ExperimentReport; report::write_experiment_outputs writes it.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "tagnav/report/figure.hpp"

namespace tagnav::repro {

/// Progress: the experiment running (e.g. "fig6") and the fraction of the whole run done.
/// Called from worker threads, but never concurrently (the runner serialises the calls).
using ReproProgress = std::function<void(std::string_view experiment, double fraction)>;

struct ReproOptions {
  /// Simulation seeds; every experiment runs each of its configurations once per seed and
  /// reports the mean and the spread (min..max) over seeds. Non-empty.
  std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5};
  unsigned threads = 2;  ///< worker threads for independent runs, >= 1
  /// Experiment ids to run (see togashi_experiments() / song_experiments()); empty = all.
  std::vector<std::string> only;
  ReproProgress progress;  ///< may be empty
  /// Throws tagnav::Error naming the bad field (empty seeds, threads 0).
  void validate() const;
};

/// One experiment a paper runner offers.
struct ExperimentInfo {
  std::string id;           ///< e.g. "fig6", "table3"
  std::string description;  ///< one line, for `tagnav reproduce --help` / `--list`
};

/// T: fig5, fig6, fig7, fig8, fig9, fig10, table5.
[[nodiscard]] std::vector<ExperimentInfo> togashi_experiments();
/// S: table1, table2, table3, table4, fig16.
[[nodiscard]] std::vector<ExperimentInfo> song_experiments();

/// Runs the selected Togashi experiments. Throws tagnav::Error on an unknown id in `only`.
[[nodiscard]] report::ExperimentReport reproduce_togashi(const ReproOptions& options);
/// Runs the selected Song experiments. Throws tagnav::Error on an unknown id in `only`.
[[nodiscard]] report::ExperimentReport reproduce_song(const ReproOptions& options);

}  // namespace tagnav::repro
