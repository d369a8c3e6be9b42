#pragma once
// Internal to the Song reproduction: the experiments of S §6 as jobs plus an assembler that
// turns the jobs' outcomes into tables and figures (src/repro/song_table1.cpp,
// song_drives.cpp; orchestrated by song.cpp).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "song_runs.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::repro::song {

/// A drive experiment (Tables 2-4, Fig. 16): its drives and how their outcomes become
/// tables and figures (outcomes in jobs order).
struct DriveExperiment {
  std::string id;
  std::vector<DriveJob> jobs;
  std::function<void(const std::vector<DriveOutcome>& outcomes, report::ExperimentReport& out)>
      assemble;
};

[[nodiscard]] DriveExperiment table2_experiment(const std::vector<std::uint64_t>& seeds);
[[nodiscard]] DriveExperiment table3_experiment(const std::vector<std::uint64_t>& seeds);
[[nodiscard]] DriveExperiment table4_experiment(const std::vector<std::uint64_t>& seeds);
[[nodiscard]] DriveExperiment fig16_experiment(const std::vector<std::uint64_t>& seeds);
/// Not in S: Tables 3-4's vehicle-sensor methods without / with the non-holonomic
/// pseudo-measurement (an ablation of our option, docs/reproduction/song.md).
[[nodiscard]] DriveExperiment nonholonomic_experiment(const std::vector<std::uint64_t>& seeds);

/// Jobs table1 runs (three channels per seed).
[[nodiscard]] std::size_t table1_job_count(const ReproOptions& options);
/// S Table 1: LS-SVM vs propagation model in the three calibration channels.
void run_table1(const ReproOptions& options, ProgressCounter& progress,
                report::ExperimentReport& out);

}  // namespace tagnav::repro::song
