// tagnav export: estimates or ground truth to TUM (`t x y z qx qy qz qw`, for evo and the TUM
// tools) or GeoJSON (WGS-84 through the dataset origin, for map viewers).

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/report/export.hpp"

namespace tagnav::cli {
namespace {

struct ExportOptions {
  std::string dataset;
  std::string estimates;
  bool groundtruth = false;
  std::string format = "tum";
  std::string output;
  std::vector<double> origin;  // lat, lon, h when the dataset has none
};

void run_export(const ExportOptions& options) {
  if (options.estimates.empty() == !options.groundtruth) {
    throw Error("", 0, "--estimates", "give exactly one of --estimates FILE or --groundtruth");
  }
  const io::Dataset dataset = io::read_dataset(options.dataset);
  std::vector<estimators::Estimate> estimates;
  if (options.groundtruth) {
    if (dataset.groundtruth.empty())
      throw Error(options.dataset, 0, "groundtruth.csv", "the dataset has no ground truth");
    for (const auto& record : dataset.groundtruth) {
      estimators::Estimate e;
      e.t = record.t;
      e.position = record.position;
      e.has_yaw = true;
      e.yaw = record.yaw;
      e.lane = record.lane;
      e.lane_prob = 1.0;
      estimates.push_back(e);
    }
  } else {
    estimates = eval::read_estimates_file(options.estimates);
  }
  std::ofstream out(options.output);
  if (!out) throw Error(options.output, 0, "-o", "cannot open for writing");
  if (options.format == "tum") {
    report::write_tum(out, options.groundtruth ? report::tum_poses(dataset.groundtruth)
                                               : report::tum_poses(estimates));
  } else {
    io::GeodeticOrigin origin;
    if (!options.origin.empty()) {
      origin = {options.origin[0], options.origin[1], options.origin[2]};
    } else if (dataset.meta.origin) {
      origin = *dataset.meta.origin;
    } else {
      throw Error(
          options.dataset + "/dataset.yaml", 0, "origin",
          "GeoJSON needs a geodetic origin: the dataset declares none (simulated drives are "
          "in ENU only); give one with --origin LAT LON H");
    }
    const geo::LocalFrame frame(origin.latitude_deg, origin.longitude_deg, origin.height_m);
    const std::string name = options.groundtruth
                                 ? "ground truth"
                                 : std::filesystem::path(options.estimates).stem().string();
    report::write_geojson(out, estimates, frame, name);
  }
  out.flush();
  if (!out) throw Error(options.output, 0, "-o", "write failed");
  std::cout << "wrote " << options.output << " (" << estimates.size() << " poses, "
            << options.format << ")\n";
}

}  // namespace

void add_export_command(CLI::App& app, GlobalOptions& /*global*/) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* command = app.add_subcommand(
      "export",
      "Export estimates or the ground truth as a TUM trajectory (t x y z qx qy qz qw) or GeoJSON");
  command->add_option("DIR", options->dataset, "Dataset directory")->required();
  command->add_option("-e,--estimates", options->estimates, "Estimates CSV (tagnav locate -o)");
  command->add_flag("--groundtruth", options->groundtruth,
                    "Export the dataset's groundtruth.csv instead");
  command->add_option("-f,--format", options->format, "tum or geojson")
      ->check(CLI::IsMember({"tum", "geojson"}))
      ->capture_default_str();
  command->add_option("-o,--output", options->output, "File to write")->required();
  command
      ->add_option("--origin", options->origin,
                   "Geodetic origin of the ENU frame for GeoJSON: LAT LON H (deg, deg, m); "
                   "overrides the dataset's")
      ->expected(3);
  command->callback([options] { run_export(*options); });
}

}  // namespace tagnav::cli
