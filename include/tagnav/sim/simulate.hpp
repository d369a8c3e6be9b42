#pragma once
/// \file
/// One call from a scenario to a dataset (format v1) with ground truth: the library entry
/// point of `tagnav simulate` and of the experiments. Deterministic: the same scenario and
/// seed give the same Dataset (and, through io::write_dataset, byte-identical files).

#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/sim/rfid.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::sim {

/// Progress report: stage name ("trajectory", "rfid", "imu", "wheel", "compass", "ranges",
/// "gnss", "odometry", "groundtruth") and the fraction of the whole run done, in [0, 1].
using ProgressCallback = std::function<void(std::string_view stage, double fraction)>;

/// What a run produced besides the dataset.
struct SimulationSummary {
  double duration_s = 0.0;
  std::size_t tags = 0;
  RfidStats rfid;
};

/// The road polyline of a scenario (sampled from its analytic centreline).
[[nodiscard]] geo::RoadSpec scenario_road_spec(const Scenario& scenario);
/// The tags one layout entry of a scenario places on `road` (no id or seed handling).
[[nodiscard]] std::vector<site::Tag> layout_tags(const TagLayoutScenario& layout,
                                                 const geo::Road& road);
/// The tags of a scenario on its road (all layouts, in order). `seed` only matters when
/// the channel writes each tag's true r(1). Throws tagnav::Error on colliding ids.
[[nodiscard]] std::vector<site::Tag> scenario_tags(const Scenario& scenario, const geo::Road& road,
                                                   std::uint64_t seed);

/// Simulates the scenario with `seed` (use scenario.seed for the file's own). Throws
/// tagnav::Error when the scenario is invalid. `progress` may be empty; `summary` may be null.
[[nodiscard]] io::Dataset simulate(const Scenario& scenario, std::uint64_t seed,
                                   const ProgressCallback& progress = {},
                                   SimulationSummary* summary = nullptr);

}  // namespace tagnav::sim
