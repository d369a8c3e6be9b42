// `tagnav plan`: the sweep, T §VI's cost model and the Pareto front (repro/plan.hpp).
#include "tagnav/repro/plan.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>

#include "benchmark_drive.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/repro/parallel.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Two-sided 95 % of a zero-mean Gaussian: P(|e| <= 1.96 σ) = 0.95.
constexpr double kGaussian95 = 1.959963984540054;
// The bound's first seconds are its prior (3 m start σ), not the layout: left out of the
// summary (the methods' scores skip nothing, they are scored in the tagged window).
constexpr double kBoundSettleS = 3.0;

int line_of(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 0; }

[[noreturn]] void fail(const std::string& source, const YAML::Node& node, const std::string& field,
                       const std::string& message) {
  throw Error(source, line_of(node), field, message);
}

double number(const std::string& source, const YAML::Node& node, const std::string& field) {
  try {
    const double value = node.as<double>();
    if (std::isfinite(value)) return value;
  } catch (const YAML::Exception&) {
  }
  fail(source, node, field, "expected a finite number");
}

template <typename T, typename F>
std::vector<T> list(const std::string& source, const YAML::Node& node, const std::string& field,
                    F&& item) {
  if (!node.IsSequence() || node.size() == 0)
    fail(source, node, field, "expected a non-empty list");
  std::vector<T> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(item(node[i], field + "[" + std::to_string(i) + "]"));
  }
  return out;
}

void check_keys(const std::string& source, const YAML::Node& map, const std::string& field,
                const std::vector<std::string>& known) {
  if (!map.IsMap()) fail(source, map, field, "expected a mapping");
  for (const auto& entry : map) {
    if (!entry.first.IsScalar()) fail(source, entry.first, field, "a key must be a plain name");
    const std::string key = entry.first.Scalar();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string names;
      for (const auto& k : known) names += (names.empty() ? "" : ", ") + k;
      fail(source, entry.first, field.empty() ? key : field + "." + key,
           "unknown key '" + key + "' (known here: " + names + ")");
    }
  }
}

PlanLayout parse_layout(const std::string& source, const YAML::Node& node,
                        const std::string& field) {
  const std::string name = node.IsScalar() ? node.as<std::string>() : "";
  if (name == "edges") return PlanLayout::kEdges;
  if (name == "lane_boundaries") return PlanLayout::kLaneBoundaries;
  if (name == "walls") return PlanLayout::kWalls;
  if (name == "clustered") return PlanLayout::kClustered;
  fail(source, node, field,
       "unknown layout '" + name + "' (expected edges, lane_boundaries, walls or clustered)");
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

YAML::Node layout_node(const PlanCandidate& c) {
  YAML::Node n(YAML::NodeType::Map);
  switch (c.layout) {
    case PlanLayout::kEdges:
    case PlanLayout::kLaneBoundaries:
      n["layout"] = "boundaries";
      n["spacing_m"] = c.spacing_m;
      n["boundaries"] = c.layout == PlanLayout::kEdges ? "edges" : "all";
      break;
    case PlanLayout::kWalls:
      n["layout"] = "walls";
      n["spacing_m"] = c.spacing_m;
      break;
    case PlanLayout::kClustered:
      // S §5.1: 2 x 2 tags 6 m apart every 30 m: the tags of a group a fifth of the period apart.
      n["layout"] = "clustered";
      n["group_period_m"] = c.spacing_m;
      n["tag_spacing_m"] = c.spacing_m / 5.0;
      n["tags_per_wall"] = 2;
      break;
  }
  return n;
}

}  // namespace

void CostModel::validate() const {
  auto require = [](bool ok, const char* field, const char* message) {
    if (!ok) throw Error("", 0, std::string("cost.") + field, message);
  };
  for (const auto& [value, field] :
       {std::pair{tag_usd, "tag_usd"}, std::pair{battery_usd, "battery_usd"},
        std::pair{install_labour_usd, "install_labour_usd"},
        std::pair{battery_labour_usd, "battery_labour_usd"},
        std::pair{replace_labour_usd, "replace_labour_usd"},
        std::pair{horizon_years, "horizon_years"}}) {
    require(std::isfinite(value) && value >= 0.0, field, "expected a finite value >= 0");
  }
  require(battery_life_years > 0.0, "battery_life_years", "expected a life > 0 years");
  require(tag_lifetime_years > 0.0, "tag_lifetime_years", "expected a lifetime > 0 years");
}

Cost price(const CostModel& model, double tags_per_km) {
  Cost cost;
  cost.tags_per_km = tags_per_km;
  cost.install_usd_per_km = tags_per_km * (model.tag_usd + model.install_labour_usd);
  // T §VI: with tags installed on random days, tags / battery life batteries are changed and
  // tags / lifetime tags replaced every year (T: 14 batteries and 3 tags a day for 5,000 tags).
  cost.maintenance_usd_per_km_year =
      tags_per_km / model.battery_life_years * (model.battery_usd + model.battery_labour_usd) +
      tags_per_km / model.tag_lifetime_years * (model.tag_usd + model.replace_labour_usd);
  cost.total_usd_per_km =
      cost.install_usd_per_km + model.horizon_years * cost.maintenance_usd_per_km_year;
  return cost;
}

std::string to_string(PlanLayout layout) {
  switch (layout) {
    case PlanLayout::kEdges:
      return "edges";
    case PlanLayout::kLaneBoundaries:
      return "lane_boundaries";
    case PlanLayout::kWalls:
      return "walls";
    case PlanLayout::kClustered:
      return "clustered";
  }
  return "?";
}

PlanSpec parse_plan(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw Error(source_name, e.mark.line + 1, "", std::string("invalid YAML: ") + e.msg);
  }
  PlanSpec spec;
  spec.source = source_name;
  const std::string& src = source_name;
  check_keys(src, root, "", {"road", "profile", "speed_kmh", "segment_m", "seed", "sweep", "cost"});
  if (!root["road"] || !root["road"].IsMap()) fail(src, root, "road", "a `road:` map is required");
  spec.road_yaml = YAML::Dump(root["road"]);
  if (root["profile"]) {
    if (!root["profile"].IsScalar())
      fail(src, root["profile"], "profile", "expected togashi or song");
    spec.profile = root["profile"].Scalar();
    if (spec.profile != "togashi" && spec.profile != "song")
      fail(src, root["profile"], "profile", "expected togashi or song");
  }
  if (root["speed_kmh"]) {
    spec.speed_kmh = number(src, root["speed_kmh"], "speed_kmh");
    if (!(spec.speed_kmh > 0.0 && spec.speed_kmh <= 200.0))
      fail(src, root["speed_kmh"], "speed_kmh", "expected a speed in (0, 200] km/h");
  }
  if (root["segment_m"]) {
    spec.segment_m = number(src, root["segment_m"], "segment_m");
    if (!(spec.segment_m >= 50.0 && spec.segment_m <= 5000.0))
      fail(src, root["segment_m"], "segment_m", "expected a length in [50, 5000] m");
  }
  if (root["seed"]) {
    const double seed = number(src, root["seed"], "seed");
    if (!(seed >= 0.0 && seed == std::floor(seed)))
      fail(src, root["seed"], "seed", "expected an integer >= 0");
    spec.seed = static_cast<std::uint64_t>(seed);
  }
  if (const YAML::Node sweep = root["sweep"]) {
    check_keys(src, sweep, "sweep",
               {"spacing_m", "layouts", "antennas", "tx_interval_s", "tag_power_db"});
    auto positive = [&](const YAML::Node& n, const std::string& f) {
      const double v = number(src, n, f);
      if (!(v > 0.0)) fail(src, n, f, "expected a value > 0");
      return v;
    };
    if (sweep["spacing_m"])
      spec.spacings_m = list<double>(src, sweep["spacing_m"], "sweep.spacing_m", positive);
    if (sweep["tx_interval_s"])
      spec.tx_intervals_s =
          list<double>(src, sweep["tx_interval_s"], "sweep.tx_interval_s", positive);
    if (sweep["tag_power_db"]) {
      spec.tag_powers_db = list<double>(src, sweep["tag_power_db"], "sweep.tag_power_db",
                                        [&](const YAML::Node& n, const std::string& f) {
                                          const double v = number(src, n, f);
                                          if (std::abs(v) > 30.0)
                                            fail(src, n, f, "expected an offset in [-30, 30] dB");
                                          return v;
                                        });
    }
    if (sweep["layouts"]) {
      spec.layouts = list<PlanLayout>(
          src, sweep["layouts"], "sweep.layouts",
          [&](const YAML::Node& n, const std::string& f) { return parse_layout(src, n, f); });
    }
    if (sweep["antennas"]) {
      spec.antennas = list<int>(src, sweep["antennas"], "sweep.antennas",
                                [&](const YAML::Node& n, const std::string& f) {
                                  const double v = number(src, n, f);
                                  if (v != 1 && v != 2 && v != 4 && v != 8)
                                    fail(src, n, f, "expected 1, 2, 4 or 8 antennas");
                                  return static_cast<int>(v);
                                });
    }
  }
  if (const YAML::Node cost = root["cost"]) {
    check_keys(src, cost, "cost",
               {"tag_usd", "battery_usd", "battery_life_years", "tag_lifetime_years",
                "install_labour_usd", "battery_labour_usd", "replace_labour_usd", "horizon_years"});
    auto read = [&](const char* key, double& value) {
      if (cost[key]) value = number(src, cost[key], std::string("cost.") + key);
    };
    CostModel& m = spec.cost;
    read("tag_usd", m.tag_usd);
    read("battery_usd", m.battery_usd);
    read("battery_life_years", m.battery_life_years);
    read("tag_lifetime_years", m.tag_lifetime_years);
    read("install_labour_usd", m.install_labour_usd);
    read("battery_labour_usd", m.battery_labour_usd);
    read("replace_labour_usd", m.replace_labour_usd);
    read("horizon_years", m.horizon_years);
    try {
      m.validate();
    } catch (const Error& e) {
      throw Error(src, line_of(cost), e.where().field, e.issues().front().message);
    }
  }
  // The road is checked by the scenario parser, on the first candidate's scenario.
  (void)plan_scenario(spec, plan_candidates(spec).front());
  return spec;
}

PlanSpec load_plan(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, 0, "", "cannot open the plan file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_plan(text.str(), path);
}

std::vector<PlanCandidate> plan_candidates(const PlanSpec& spec) {
  std::vector<PlanCandidate> out;
  for (const double spacing : spec.spacings_m)
    for (const PlanLayout layout : spec.layouts)
      for (const int antennas : spec.antennas)
        for (const double tx : spec.tx_intervals_s)
          for (const double power : spec.tag_powers_db)
            out.push_back({spacing, layout, antennas, tx, power});
  return out;
}

sim::Scenario plan_scenario(const PlanSpec& spec, const PlanCandidate& candidate) {
  YAML::Node road = YAML::Load(spec.road_yaml);
  // The road is the user's: a value that is not what it should be is left as it is here, for
  // sim::parse_scenario below to refuse with its line and field (as<T>() would throw
  // yaml-cpp's own exception instead).
  auto number = [&](const char* key, double fallback) {
    const YAML::Node node = road[key];
    if (!node || !node.IsScalar()) return fallback;
    try {
      return node.as<double>();
    } catch (const YAML::Exception&) {
      return fallback;
    }
  };
  const std::string shape =
      !road["shape"] ? "straight" : (road["shape"].IsScalar() ? road["shape"].Scalar() : "");
  // A uniform straight road: its bound per station is the same everywhere, so a stretch of
  // segment_m stands for every km (the cost is per km). Other shapes are simulated whole.
  if (shape == "straight") {
    const double length = road["length_m"] ? number("length_m", kNaN) : 100.0;
    if (std::isfinite(length)) road["length_m"] = std::min(length, spec.segment_m + 10.0);
  }
  const bool tunnel = number("tunnel_height_m", 0.0) > 0.0;
  YAML::Node s(YAML::NodeType::Map);
  s["name"] = "plan";
  s["description"] = "tagnav plan candidate";
  s["seed"] = spec.seed;
  s["profile"] = spec.profile;
  s["road"] = road;
  s["tags"] = layout_node(candidate);
  s["motion"]["start_station_m"] = 5.0;
  s["motion"]["start_lane"] = 0;
  s["motion"]["initial_speed_kmh"] = spec.speed_kmh;
  s["channel"]["profile"] = spec.profile;
  if (tunnel) s["channel"]["propagation"] = "image";
  s["sensors"]["profile"] = spec.profile;
  sim::Scenario scenario = sim::parse_scenario(YAML::Dump(s), spec.source + " (road)");
  // The car: the profile's body and antenna height, the candidate's antennas.
  const auto& v = scenario.vehicle;
  const double h = v.antennas.empty() ? 0.5 : v.antennas.front().z();
  std::vector<Eigen::Vector3d> arms;
  switch (candidate.antennas) {
    case 1:
      arms = {{0.0, 0.0, h}};
      break;
    case 2:
      arms = {{0.0, 0.5 * v.width_m, h}, {0.0, -0.5 * v.width_m, h}};
      break;
    case 4:
      arms = sim::antenna_preset("corners4", v.length_m, v.width_m, h);
      break;
    default:
      arms = sim::antenna_preset("corners_midsides8", v.length_m, v.width_m, h);
      break;
  }
  scenario.vehicle.antennas = arms;
  scenario.channel.tx_interval_s = candidate.tx_interval_s;
  scenario.channel.tx_jitter_s =
      std::min(scenario.channel.tx_jitter_s, 0.2 * candidate.tx_interval_s);
  scenario.channel.air_time_s =
      std::min(scenario.channel.air_time_s, 0.2 * candidate.tx_interval_s);
  scenario.channel.r1_dbm += candidate.tag_power_db;
  scenario.validate();
  return scenario;
}

void PlanOptions::validate() const {
  if (!(target_lateral_p95_m > 0.0))
    throw Error("", 0, "target_lateral_p95", "expected a target > 0 m");
  if (threads == 0) throw Error("", 0, "threads", "must be >= 1");
  const auto known = estimators::method_names();
  for (const auto& m : methods) {
    if (std::find(known.begin(), known.end(), m) == known.end())
      throw Error("", 0, "methods", "unknown method '" + m + "'");
  }
}

std::vector<std::size_t> pareto_front(const std::vector<double>& a, const std::vector<double>& b) {
  TAGNAV_CHECK(a.size() == b.size(), "pareto_front: sizes differ");
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < a.size() && !dominated; ++j) {
      if (j == i || !std::isfinite(a[j]) || !std::isfinite(b[j])) continue;
      dominated = a[j] <= a[i] && b[j] <= b[i] && (a[j] < a[i] || b[j] < b[i]);
    }
    if (!dominated) front.push_back(i);
  }
  return front;
}

PlanResult run_plan(const PlanSpec& spec, const PlanOptions& options) {
  options.validate();
  spec.cost.validate();
  const auto start = std::chrono::steady_clock::now();
  PlanResult result;
  result.spec = spec;
  result.options = options;
  const auto candidates = plan_candidates(spec);
  result.rows.resize(candidates.size());
  std::mutex progress_mutex;
  std::size_t done = 0;
  const std::size_t total = candidates.size() + std::min(options.max_simulated, candidates.size());
  auto report = [&](const std::string& stage) {
    const std::lock_guard lock(progress_mutex);
    ++done;
    if (options.progress) options.progress(stage, static_cast<double>(done) / total);
  };

  // Phase 1: the bound of every candidate (fast: one simulated stretch each).
  parallel_for(candidates.size(), options.threads, [&](std::size_t i) {
    PlanRow& row = result.rows[i];
    row.candidate = candidates[i];
    const sim::Scenario scenario = plan_scenario(spec, candidates[i]);
    const io::Dataset dataset = sim::simulate(scenario, spec.seed);
    const estimators::DatasetContext context(dataset, nullptr);
    row.tags_simulated = dataset.tags.size();
    const double road_km = context.road() != nullptr ? context.road()->length_m() / 1000.0 : 0.0;
    row.cost =
        price(spec.cost, road_km > 0.0 ? static_cast<double>(dataset.tags.size()) / road_km : kNaN);
    bound::BoundOptions bound_options;
    if (!dataset.groundtruth.empty()) {
      bound_options.summary_start_s = dataset.groundtruth.front().t + kBoundSettleS;
      bound_options.summary_end_s = dataset.groundtruth.back().t;
    }
    row.bound_cross_m = row.bound_lateral_p95_m = row.bound_horizontal_m = kNaN;
    try {
      const bound::BoundResult b =
          bound::compute_bound(dataset, bound::channel_information(scenario), bound_options);
      row.bound_cross_m = b.rms_cross_m;
      row.bound_horizontal_m = b.rms_horizontal_m;
      row.bound_lateral_p95_m = kGaussian95 * b.rms_cross_m;
    } catch (const Error&) {
      // No bound (e.g. no reading at all): the candidate stays off the front (NaN).
    }
    report("bound");
  });

  // The front of cross-track 95 % against cost.
  std::vector<double> accuracy, cost;
  for (const auto& row : result.rows) {
    accuracy.push_back(row.bound_lateral_p95_m);
    cost.push_back(row.cost.total_usd_per_km);
  }
  std::vector<std::size_t> front = pareto_front(accuracy, cost);
  for (const auto i : front) result.rows[i].pareto = true;
  std::sort(front.begin(), front.end(),
            [&](std::size_t x, std::size_t y) { return cost[x] < cost[y]; });

  // Phase 2: the methods on the front (cheapest first), the benchmark protocol.
  const std::vector<std::string> methods =
      options.methods.empty() ? estimators::method_names() : options.methods;
  const std::size_t n_sim = std::min(options.max_simulated, front.size());
  parallel_for(n_sim, options.threads, [&](std::size_t k) {
    PlanRow& row = result.rows[front[k]];
    const sim::Scenario scenario = plan_scenario(spec, row.candidate);
    const detail::Drive drive = detail::simulate_drive(scenario, "plan", spec.seed, true, false);
    row.simulated = true;
    row.best_rms_m = row.best_lateral_p95_m = row.best_lane_rate = kNaN;
    for (const auto& method : methods) {
      const BenchmarkRun run = detail::run_one(drive, method);
      if (std::isfinite(run.rms_m) && !(run.rms_m >= row.best_rms_m)) {
        row.best_method = method;
        row.best_rms_m = run.rms_m;
        row.best_lateral_p95_m = run.lateral_p95_m;
        row.best_lane_rate = run.lane_rate;
      }
    }
    report("simulate");
  });

  for (std::size_t i = 0; i < result.rows.size(); ++i) {
    const PlanRow& row = result.rows[i];
    // Cheapest first; between equal costs the more accurate (more antennas cost nothing per
    // km of road).
    auto better = [&](long best, double PlanRow::*accuracy) {
      if (best < 0) return true;
      const PlanRow& b = result.rows[static_cast<std::size_t>(best)];
      return row.cost.total_usd_per_km < b.cost.total_usd_per_km ||
             (row.cost.total_usd_per_km == b.cost.total_usd_per_km && row.*accuracy < b.*accuracy);
    };
    if (row.bound_lateral_p95_m <= options.target_lateral_p95_m &&
        better(result.cheapest_by_bound, &PlanRow::bound_lateral_p95_m))
      result.cheapest_by_bound = static_cast<long>(i);
    if (row.simulated && row.best_lateral_p95_m <= options.target_lateral_p95_m &&
        better(result.cheapest_by_simulation, &PlanRow::best_lateral_p95_m))
      result.cheapest_by_simulation = static_cast<long>(i);
  }
  result.wall_time_s = seconds_since(start);
  return result;
}

}  // namespace tagnav::repro
