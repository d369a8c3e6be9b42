// tagnav simulate SCENARIO.yaml -o DIR [--seed N]: writes a simulated dataset (format v1, v2
// when the scenario simulates ranges, GNSS or odometry)
// with ground truth (docs/scenarios.md). `tagnav simulate --calibration-samples CHANNEL -o
// FILE` writes S §6.1 calibration samples instead (docs/simulator.md).

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include "commands.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/sim/calibration.hpp"
#include "tagnav/sim/profiles.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::cli {
namespace {

struct SimulateOptions {
  std::string scenario;
  std::string output;
  std::optional<std::uint64_t> seed;
  std::string calibration_channel;
  std::string calibration_means;
  bool json = false;
  bool quiet = false;
};

void run_calibration(const SimulateOptions& options) {
  sim::CalibrationOptions calibration;
  calibration.site = sim::calibration_site_from_name(options.calibration_channel);
  calibration.seed = options.seed.value_or(1);
  const sim::CalibrationData data = sim::generate_calibration_samples(calibration);
  std::ostringstream comment;
  comment << "tagnav " << TAGNAV_VERSION << " calibration samples, S §6.1 protocol; channel "
          << options.calibration_channel << "; seed " << calibration.seed << "\n"
          << "rssi: normalised 0-255 = 255 * (P_dBm - (" << data.channel.normalised_dbm_at_0
          << ")) / (" << data.channel.normalised_dbm_at_255 << " - ("
          << data.channel.normalised_dbm_at_0 << "))";
  sim::write_calibration_csv(data.raw, options.output, comment.str() + "\nraw readings at 1 Hz");
  if (!options.calibration_means.empty()) {
    sim::write_calibration_csv(
        data.means, options.calibration_means,
        comment.str() + "\nmean per location and tag (S: the true RSS of the location)");
  }
  if (options.json) {
    std::cout << "{\"channel\": \"" << options.calibration_channel
              << "\", \"raw\": " << data.raw.size() << ", \"means\": " << data.means.size()
              << "}\n";
  } else {
    std::cout << "wrote " << options.output << ": " << data.raw.size() << " readings ("
              << data.means.size() << " location x tag means)\n";
  }
}

void run_simulate(const SimulateOptions& options, const GlobalOptions& global) {
  if (options.scenario.empty()) {
    throw Error("", 0, "SCENARIO", "give a scenario file, or --calibration-samples CHANNEL");
  }
  const sim::Scenario scenario = sim::load_scenario(options.scenario);
  const std::uint64_t seed = options.seed.value_or(scenario.seed);
  const bool show_progress = !global.quiet && !options.quiet && isatty(STDERR_FILENO) != 0;
  sim::ProgressCallback progress;
  if (show_progress) {
    progress = [](std::string_view stage, double fraction) {
      std::fprintf(stderr, "\rsimulate: %-12.*s %3.0f%%", static_cast<int>(stage.size()),
                   stage.data(), 100.0 * fraction);
      if (fraction >= 1.0) std::fputc('\n', stderr);
      std::fflush(stderr);
    };
  }
  sim::SimulationSummary summary;
  const io::Dataset dataset = sim::simulate(scenario, seed, progress, &summary);
  io::write_dataset(dataset, options.output);
  const auto& r = summary.rfid;
  // The format-v2 sensors are named only when simulated, so existing outputs stay as they were.
  std::string v2_json, v2_text;
  for (const auto& [name, count] :
       {std::pair{"ranges", dataset.ranges.size()}, std::pair{"gnss", dataset.gnss.size()},
        std::pair{"odometry", dataset.odometry.size()}}) {
    if (count == 0) continue;
    v2_json += ", \"" + std::string(name) + "\": " + std::to_string(count);
    v2_text += std::to_string(count) + " " + name + ", ";
  }
  if (options.json) {
    std::cout << "{\"output\": \"" << options.output << "\", \"seed\": " << seed
              << ", \"duration_s\": " << summary.duration_s << ", \"tags\": " << summary.tags
              << ", \"rfid_readings\": " << dataset.rfid.size()
              << ", \"packets_transmitted\": " << r.transmitted
              << ", \"packets_received\": " << r.received
              << ", \"packets_collided\": " << r.collided
              << ", \"packets_not_heard\": " << r.not_heard << ", \"packets_outage\": " << r.outage
              << ", \"dead_tags\": " << r.dead_tags << ", \"imu\": " << dataset.imu.size()
              << ", \"wheel\": " << dataset.wheel.size()
              << ", \"compass\": " << dataset.compass.size() << v2_json
              << ", \"groundtruth\": " << dataset.groundtruth.size() << "}\n";
  } else {
    std::cout << "wrote " << options.output << ": " << summary.duration_s << " s, " << summary.tags
              << " tags, " << dataset.rfid.size() << " rfid readings (" << r.received << " of "
              << r.transmitted << " packets decoded, " << r.collided << " collided), "
              << dataset.imu.size() << " imu, " << dataset.wheel.size() << " wheel, "
              << dataset.compass.size() << " compass, " << v2_text << dataset.groundtruth.size()
              << " ground truth rows; seed " << seed << "\n";
  }
}

}  // namespace

void add_simulate_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* command = app.add_subcommand(
      "simulate",
      "Simulate a drive from a scenario file and write a dataset directory (format v1; v2\n"
      "when it simulates ranges, GNSS or odometry) with ground truth; or, with\n"
      "--calibration-samples, write S §6.1 calibration samples.");
  command->add_option("SCENARIO", options->scenario, "Scenario YAML file (docs/scenarios.md)");
  command
      ->add_option("-o,--output", options->output,
                   "Output dataset directory (or CSV file with --calibration-samples)")
      ->required();
  command->add_option("--seed", options->seed, "Random seed (default: the scenario's seed)");
  command
      ->add_option("--calibration-samples", options->calibration_channel,
                   "Write calibration samples for a channel: laboratory, outdoor or tunnel")
      ->check(CLI::IsMember({"laboratory", "outdoor", "tunnel"}));
  command->add_option("--means", options->calibration_means,
                      "With --calibration-samples: also write the per-location means to this CSV");
  command->add_flag("--json", options->json, "Print the run summary as JSON");
  command->add_flag("-q,--quiet", options->quiet, "No progress output on stderr");
  command->callback([options, &global] {
    if (!options->calibration_channel.empty()) {
      if (!options->scenario.empty())
        throw Error("", 0, "SCENARIO", "give a scenario or --calibration-samples, not both");
      run_calibration(*options);
    } else {
      if (!options->calibration_means.empty())
        throw Error("", 0, "--means", "--means needs --calibration-samples");
      run_simulate(*options, global);
    }
  });
}

}  // namespace tagnav::cli
