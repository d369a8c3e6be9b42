// locate_drive DIR METHOD [ESTIMATES.csv]: reads a dataset directory, runs one method over it,
// optionally writes its estimates.csv, and prints the horizontal RMS error against the
// dataset's ground truth: `tagnav locate` + `tagnav evaluate` in thirty lines of library calls,
// built against an installed tagnav (find_package(tagnav), tagnav::tagnav).
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <exception>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/io/dataset_io.hpp"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: locate_drive DIR METHOD [ESTIMATES.csv]\n");
    return 2;
  }
  try {
    const tagnav::io::Dataset dataset = tagnav::io::read_dataset(argv[1]);
    // No ranging model: each method uses its documented default (as `tagnav locate` does).
    const tagnav::estimators::DatasetContext context(dataset, nullptr);
    const YAML::Node defaults(YAML::NodeType::Map);
    const tagnav::estimators::RunResult run =
        tagnav::estimators::run_method(argv[2], defaults, dataset, context);
    if (argc == 4) tagnav::eval::write_estimates_file(argv[3], run.estimates);
    std::printf("%s: %zu estimates from %zu events\n", run.method.c_str(), run.estimates.size(),
                run.events_total);
    if (!dataset.groundtruth.empty()) {
      const tagnav::eval::Metrics metrics =
          tagnav::eval::evaluate(run.estimates, dataset.groundtruth, context.road());
      std::printf("horizontal error: RMS %.3f m over %zu epochs\n", metrics.horizontal.rms,
                  metrics.epochs_scored);
    }
  } catch (const tagnav::Error& error) {
    for (const auto& issue : error.issues())
      std::fprintf(stderr, "locate_drive: error: %s\n", issue.to_string().c_str());
    return 1;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "locate_drive: %s\n", error.what());
    return 3;
  }
  return 0;
}
