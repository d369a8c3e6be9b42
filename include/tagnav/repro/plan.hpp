#pragma once
/// \file
/// `tagnav plan ROAD.yaml` (issue 13.4): which tag layout gives lane-level positioning on a
/// road, and at what cost. For a road (a scenario `road:` map: length, lanes, lane width,
/// tunnel or open) and a speed, sweep tag spacing x layout x antennas per car x transmit
/// interval x tag power; for each candidate simulate a representative stretch of the road and
/// compute its posterior Cramér-Rao bound (bound/pcrb.hpp, fast), price it with T §VI's cost
/// model, take the Pareto front of cross-track 95 % against cost per km, and run the methods
/// on the front's candidates (the benchmark protocol) for their simulated RMS and lane rate.
/// docs/planning.md explains the model and its sources.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tagnav/report/figure.hpp"
#include "tagnav/repro/experiment.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::repro {

/// T §VI's cost model; defaults are T's values. Per km of road, in US dollars.
struct CostModel {
  double tag_usd = 25.0;            ///< active tag (T: "about 20-30 dollars"), >= 0
  double battery_usd = 1.0;         ///< single-use battery (T: "less than 1 dollar"), >= 0
  double battery_life_years = 1.0;  ///< (T: one year), > 0
  double tag_lifetime_years = 5.0;  ///< (T: 5 years), > 0
  double install_labour_usd = 0.0;  ///< per tag installed (T gives none), >= 0
  double battery_labour_usd = 0.0;  ///< per battery change (T gives none), >= 0
  double replace_labour_usd = 0.0;  ///< per tag replaced (T gives none), >= 0
  double horizon_years = 5.0;       ///< cost compared = installation + horizon x maintenance, >= 0
  void validate() const;            ///< throws tagnav::Error (field = key)
};

/// What a candidate costs per km.
struct Cost {
  double tags_per_km = 0.0;
  double install_usd_per_km = 0.0;           ///< tags x (tag + install labour)
  double maintenance_usd_per_km_year = 0.0;  ///< battery changes + tag replacements per year
  double total_usd_per_km = 0.0;             ///< install + horizon x maintenance
};
/// T §VI: batteries changed tags/battery_life per year, tags replaced tags/lifetime per year.
[[nodiscard]] Cost price(const CostModel& model, double tags_per_km);

/// The tag layouts the planner sweeps (site/layout.hpp): both road edges, every lane
/// boundary (T Fig. 1), both walls (S Fig. 3), clustered groups of 2 x 2 (S §5.1; the
/// spacing is the group period, the tags of a group spacing/5 apart as S's 6 m in 30 m).
enum class PlanLayout { kEdges, kLaneBoundaries, kWalls, kClustered };
[[nodiscard]] std::string to_string(PlanLayout layout);

/// One candidate installation.
struct PlanCandidate {
  double spacing_m = 1.0;  ///< tag spacing (group period for kClustered) [m], > 0
  PlanLayout layout = PlanLayout::kEdges;
  int antennas = 8;            ///< 1 (roof centre), 2 (left/right), 4 (corners), 8 (T Tab. IV b)
  double tx_interval_s = 1.0;  ///< tag transmit interval [s], > 0
  double tag_power_db = 0.0;   ///< offset of every tag's r(1) from the profile's [dB]
};

/// A plan file (YAML, docs/planning.md), read strictly.
struct PlanSpec {
  std::string source;               ///< file name for messages
  std::string road_yaml;            ///< the `road:` map as YAML text (a scenario road)
  std::string profile = "togashi";  ///< channel, sensors and car: togashi | song
  double speed_kmh = 50.0;          ///< (0, 200]
  double segment_m = 200.0;         ///< stretch simulated per candidate [m], [50, 5000]
  std::uint64_t seed = 1;
  std::vector<double> spacings_m{0.5, 1, 2, 5, 10, 20};
  std::vector<PlanLayout> layouts{PlanLayout::kEdges, PlanLayout::kLaneBoundaries,
                                  PlanLayout::kWalls, PlanLayout::kClustered};
  std::vector<int> antennas{1, 2, 4, 8};
  std::vector<double> tx_intervals_s{1.0, 3.0};
  std::vector<double> tag_powers_db{0.0};
  CostModel cost;
};

/// Reads a plan file; throws tagnav::Error with file, line and field.
[[nodiscard]] PlanSpec load_plan(const std::string& path);
/// Parses plan YAML text (`source_name` in messages).
[[nodiscard]] PlanSpec parse_plan(const std::string& yaml_text, const std::string& source_name);

/// Every candidate of the sweep, in a fixed order (spacing, layout, antennas, interval, power).
[[nodiscard]] std::vector<PlanCandidate> plan_candidates(const PlanSpec& spec);
/// The scenario of one candidate: the road (a straight road is cut to the segment), the
/// layout over the simulated stretch, the car with its antennas at the profile's height,
/// a constant-speed drive in lane 0. Throws tagnav::Error for a road the scenario refuses.
[[nodiscard]] sim::Scenario plan_scenario(const PlanSpec& spec, const PlanCandidate& candidate);

struct PlanOptions {
  double target_lateral_p95_m = 0.5;  ///< lane-level target (cross-track 95 %) [m], > 0
  unsigned threads = 2;               ///< >= 1
  std::size_t max_simulated = 12;     ///< front candidates run with the methods (0 = none)
  std::vector<std::string> methods;   ///< for the front; empty = every method
  ReproProgress progress;             ///< may be empty
  void validate() const;
};

/// One evaluated candidate.
struct PlanRow {
  PlanCandidate candidate;
  Cost cost;
  std::size_t tags_simulated = 0;
  double bound_cross_m = 0.0;        ///< RMS filtering cross-track σ of the PCRB [m] (NaN: none)
  double bound_lateral_p95_m = 0.0;  ///< 1.96 x bound_cross_m (Gaussian 95 %) [m]
  double bound_horizontal_m = 0.0;
  bool pareto = false;      ///< on the front of (bound_lateral_p95_m, total cost)
  bool simulated = false;   ///< methods were run on it
  std::string best_method;  ///< lowest RMS among the methods run
  double best_rms_m = 0.0, best_lateral_p95_m = 0.0, best_lane_rate = 0.0;
};

struct PlanResult {
  PlanSpec spec;
  PlanOptions options;
  std::vector<PlanRow> rows;  ///< plan_candidates order
  /// Index of the cheapest row whose bound reaches the target (-1: none), and of the
  /// cheapest simulated row whose best method reaches it (-1: none).
  long cheapest_by_bound = -1;
  long cheapest_by_simulation = -1;
  double wall_time_s = 0.0;
};

/// Indices of the Pareto-optimal points (minimise both): no other point is at least as good in
/// both and better in one. NaN points are never on the front.
[[nodiscard]] std::vector<std::size_t> pareto_front(const std::vector<double>& a,
                                                    const std::vector<double>& b);

/// Runs the sweep. Results do not depend on `threads`.
[[nodiscard]] PlanResult run_plan(const PlanSpec& spec, const PlanOptions& options);

/// Writes README.md (front, answer), plan.csv (every candidate), plan.html (the Pareto
/// front plotted), tables/ and figures/. Throws tagnav::Error on I/O failure.
std::vector<std::filesystem::path> write_plan_outputs(const PlanResult& result,
                                                      const std::filesystem::path& dir);

}  // namespace tagnav::repro
