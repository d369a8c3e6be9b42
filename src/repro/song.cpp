// `tagnav reproduce song`: S Tables 1-4 and Fig. 16 on simulated data (SPEC §5.2), with the
// published values beside ours. docs/reproduction/song.md records the profile calibration.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "song_experiments.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/repro/experiment.hpp"
#include "tagnav/repro/parallel.hpp"

namespace tagnav::repro {

std::vector<ExperimentInfo> song_experiments() {
  return {
      {"table1",
       "S Table 1: LS-SVM vs propagation-model RSS fitting error in laboratory, outdoor and "
       "tunnel channels"},
      {"table2", "S Table 2: RFID-EKF vs multi-lateration in the comprehensive tunnel"},
      {"table3", "S Table 3: RFID-EKF, Fusion-EKF, FUKF and DR in the straight tunnel"},
      {"table4", "S Table 4: the seven motion patterns x four algorithms"},
      {"fig16", "S Fig. 16: speed error, raw wheel speed vs filtered estimate"},
      {"nonholonomic",
       "Not in S: Tables 3-4 for Fusion-EKF, DR and FUKF without / with the non-holonomic "
       "pseudo-measurement (our option; only with --only nonholonomic)"},
  };
}

report::ExperimentReport reproduce_song(const ReproOptions& options) {
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  const auto known = song_experiments();
  for (const auto& id : options.only) {
    if (std::none_of(known.begin(), known.end(),
                     [&](const ExperimentInfo& info) { return info.id == id; })) {
      std::string names;
      for (const auto& info : known) names += (names.empty() ? "" : ", ") + info.id;
      throw Error("", 0, "only", "unknown Song experiment '" + id + "' (known: " + names + ")");
    }
  }
  // The ablation beyond the paper runs only when asked for (--only nonholonomic).
  auto selected = [&](const std::string& id) {
    if (options.only.empty()) return id != "nonholonomic";
    return std::find(options.only.begin(), options.only.end(), id) != options.only.end();
  };

  std::vector<song::DriveExperiment> drives;
  if (selected("table2")) drives.push_back(song::table2_experiment(options.seeds));
  if (selected("table3")) drives.push_back(song::table3_experiment(options.seeds));
  if (selected("table4")) drives.push_back(song::table4_experiment(options.seeds));
  if (selected("fig16")) drives.push_back(song::fig16_experiment(options.seeds));
  if (selected("nonholonomic")) drives.push_back(song::nonholonomic_experiment(options.seeds));

  std::size_t drive_jobs = 0;
  for (const auto& d : drives) drive_jobs += d.jobs.size();
  const std::size_t ranging_jobs = drives.empty() ? 0 : options.seeds.size();
  const std::size_t table1_jobs = selected("table1") ? song::table1_job_count(options) : 0;
  song::ProgressCounter progress(options.progress, table1_jobs + ranging_jobs + drive_jobs);

  report::ExperimentReport out;
  out.title = "Song et al.: reproduction";
  if (selected("table1")) song::run_table1(options, progress, out);

  if (!drives.empty()) {
    // One LS-SVM per seed, trained on that seed's tunnel calibration session (S §6.1), shared
    // read-only by the seed's drives (ranging models are immutable and thread-safe).
    std::vector<std::shared_ptr<const ranging::RangingModel>> models(options.seeds.size());
    parallel_for(models.size(), options.threads, [&](std::size_t i) {
      models[i] = song::tunnel_ranging_model(options.seeds[i]);
      progress.job_done("ranging");
    });
    auto model_of = [&](std::uint64_t seed) -> const ranging::RangingModel& {
      const auto it = std::find(options.seeds.begin(), options.seeds.end(), seed);
      return *models[static_cast<std::size_t>(it - options.seeds.begin())];
    };

    struct Slot {
      std::size_t experiment, job;
    };
    std::vector<Slot> slots;
    std::vector<std::vector<song::DriveOutcome>> outcomes(drives.size());
    for (std::size_t e = 0; e < drives.size(); ++e) {
      outcomes[e].resize(drives[e].jobs.size());
      for (std::size_t j = 0; j < drives[e].jobs.size(); ++j) slots.push_back({e, j});
    }
    // Longest experiments first would balance better, but the jobs are many and similar.
    parallel_for(slots.size(), options.threads, [&](std::size_t i) {
      const Slot s = slots[i];
      const song::DriveJob& job = drives[s.experiment].jobs[s.job];
      outcomes[s.experiment][s.job] = song::run_drive(job, model_of(job.seed));
      progress.job_done(drives[s.experiment].id);
    });
    for (std::size_t e = 0; e < drives.size(); ++e) drives[e].assemble(outcomes[e], out);
  }

  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string seeds;
  for (const auto seed : options.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(seed);
  char timing[160];
  std::snprintf(timing, sizeof timing, "%.1f s on %u thread%s", wall_s, options.threads,
                options.threads == 1 ? "" : "s");
  out.summary =
      "Song et al. (S) §6 on simulated data: scenario presets `scenarios/song_*.yaml` (embedded), "
      "simulator profile `song` (calibration in docs/reproduction/song.md), seeds " +
      seeds +
      ". Ranging: LS-SVM (S §3) trained per seed on the simulated tunnel calibration "
      "session (S §6.1). Filters with their documented default settings (S gives no Q, R or "
      "initial covariance), but FUKF with S eq. (34)'s range update as written "
      "(`shared_scale_ranges: false`, tagnav's default is the update that does not starve "
      "the ranges: docs/methods/fukf.md); DR, Fusion-EKF and FUKF start from the truth at the "
      "first sample "
      "(S: GPS before the tunnel), RFID-EKF and multi-lateration initialise from RFID. Errors are "
      "horizontal, scored in the tunnel. Published values beside ours; "
      "ours are the mean over seeds with the min..max spread. Wall time " +
      std::string(timing) + ".";
  return out;
}

}  // namespace tagnav::repro
