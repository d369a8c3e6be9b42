// One simulated drive per (scenario, seed), every method of an experiment run on it, scored
// in the tunnel (S §6.3.1: 7-68 s of its drive).
#include "song_runs.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/ranging/calibration.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/sim/calibration.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro::song {
namespace {

// S §5.1 (Fig. 4/9): 2 x 2 tags 6 m apart every 30 m, over the walls layout's stations,
// at the same height and wall clearance.
sim::TagLayoutScenario clustered_from(const sim::TagLayoutScenario& walls) {
  sim::TagLayoutScenario layout;
  layout.kind = sim::TagLayoutScenario::Kind::kClustered;
  layout.clustered.group_period_m = 30.0;
  layout.clustered.tag_spacing_m = 6.0;
  layout.clustered.tags_per_wall = 2;
  layout.clustered.range = walls.walls.range;
  layout.clustered.mounting_height_m = walls.walls.mounting_height_m;
  layout.clustered.wall_clearance_m = walls.walls.wall_clearance_m;
  layout.clustered.first_id = walls.walls.first_id;
  return layout;
}

sim::Scenario job_scenario(const DriveJob& job) {
  sim::Scenario scenario = preset_scenario(job.preset);
  if (job.layout == Layout::kClustered) {
    if (scenario.tags.size() != 1 ||
        scenario.tags.front().kind != sim::TagLayoutScenario::Kind::kWalls) {
      throw InternalError("song reproduction: preset '" + job.preset +
                          "' has no single walls layout to cluster");
    }
    scenario.tags.front() = clustered_from(scenario.tags.front());
  }
  return scenario;
}

// Truth linearly interpolated at t (truth time-ordered, >= 2 rows, t inside).
double truth_speed_at(const std::vector<io::GroundTruthRecord>& truth, double t) {
  const auto it =
      std::lower_bound(truth.begin(), truth.end(), t,
                       [](const io::GroundTruthRecord& r, double v) { return r.t < v; });
  if (it == truth.begin()) return it->speed;
  if (it == truth.end()) return truth.back().speed;
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  return a.speed + w * (b.speed - a.speed);
}

// Methods that dead-reckon with the in-vehicle sensors between RFID updates (S §5.1: "the DR
// method is used to estimate the vehicle's position, and the RFID data is used to compensate
// for the accumulated errors").
bool uses_vehicle_sensors(const std::string& method) {
  return method == "dr" || method == "fusion-ekf" || method == "fukf";
}

YAML::Node method_config(const std::string& method, const io::Dataset& dataset,
                         const std::string& vehicle_method_options) {
  YAML::Node config(YAML::NodeType::Map);
  // S eq. (34) as written: local filter 1 on P / beta1 for its ranges too. tagnav's fukf
  // default is the update that does not starve them (FukfOptions::shared_scale_ranges); the
  // reproduction runs S's (docs/methods/fukf.md "Session 11").
  if (method == "fukf") config["shared_scale_ranges"] = false;
  if (uses_vehicle_sensors(method) && !vehicle_method_options.empty()) {
    for (const auto& entry : YAML::Load(vehicle_method_options)) {
      config[entry.first.as<std::string>()] = entry.second;
    }
  }
  if (uses_vehicle_sensors(method) && dataset.groundtruth.size() >= 2) {
    // S §6.3.1: "the GPS is available outside the tunnel". A dead-reckoning method needs a
    // starting point and the drive starts outside: DR, Fusion-EKF and FUKF start from the
    // state at the first truth sample (position, velocity, heading). Its uncertainty is a
    // GPS fix's: the documented 3 m and 0.3 rad (S §6.3.3: low-cost GPS about 3 m), and
    // 0.1 m/s for the velocity (GPS Doppler) instead of the 2 m/s default meant for a start
    // from wheel speed alone: with 2 m/s the unobservable lateral velocity (the wheel measures
    // only the speed along ψ) ran away to ~3 m/s in the first 0.4 s of some drives (DR,
    // seed 2 of song_pattern3: 63 m RMS; docs/reproduction/song.md). The RFID-only methods
    // initialise from RFID, as S Fig. 12 shows (large errors before the tunnel).
    constexpr double kGpsVelocitySigmaMps = 0.1;
    const auto& first = dataset.groundtruth.front();
    YAML::Node initial(YAML::NodeType::Map);
    initial["position"].push_back(first.position.x());
    initial["position"].push_back(first.position.y());
    initial["velocity"].push_back(first.speed * std::cos(first.yaw));
    initial["velocity"].push_back(first.speed * std::sin(first.yaw));
    initial["yaw"] = first.yaw;
    initial["sigma_velocity_mps"] = kGpsVelocitySigmaMps;
    config["initial"] = initial;
  }
  return config;
}

}  // namespace

std::pair<double, double> in_tunnel_window(const std::vector<double>& truth_t,
                                           const std::vector<double>& truth_station,
                                           double first_tag_station, double last_tag_station) {
  double t0 = std::numeric_limits<double>::infinity();
  double t1 = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < truth_t.size() && i < truth_station.size(); ++i) {
    if (truth_station[i] >= first_tag_station && truth_station[i] <= last_tag_station) {
      t0 = std::min(t0, truth_t[i]);
      t1 = std::max(t1, truth_t[i]);
    }
  }
  if (!(t0 <= t1)) {
    if (truth_t.empty()) return {0.0, 0.0};
    return {truth_t.front(), truth_t.back()};
  }
  return {t0, t1};
}

std::shared_ptr<const ranging::RangingModel> tunnel_ranging_model(std::uint64_t seed) {
  sim::CalibrationOptions options;
  options.site = sim::CalibrationSite::kTunnel;
  options.seed = seed;
  const sim::CalibrationData data = sim::generate_calibration_samples(options);
  ranging::SampleSet set;
  set.source = "simulated tunnel calibration (S §6.1), seed " + std::to_string(seed);
  for (const auto& m : data.means) set.samples.push_back({m.distance_m, m.rssi, m.tag_id, 0});
  auto fit = ranging::fit_lssvm(set);
  return std::shared_ptr<const ranging::RangingModel>(std::move(fit.model));
}

DriveOutcome run_drive(const DriveJob& job, const ranging::RangingModel& ranging) {
  const sim::Scenario scenario = job_scenario(job);
  const io::Dataset dataset = sim::simulate(scenario, job.seed);
  const estimators::DatasetContext context(dataset, &ranging);

  DriveOutcome outcome;
  outcome.tags = dataset.tags.size();
  std::vector<double> truth_t, truth_station;
  double first_station = std::numeric_limits<double>::infinity();
  double last_station = -std::numeric_limits<double>::infinity();
  if (context.road() != nullptr) {
    for (const auto& tag : dataset.tags.tags()) {
      const double s = context.road()->project(tag.position_enu).station_m;
      first_station = std::min(first_station, s);
      last_station = std::max(last_station, s);
    }
    for (const auto& row : dataset.groundtruth) {
      truth_t.push_back(row.t);
      truth_station.push_back(context.road()->project(row.position).station_m);
    }
  } else {
    for (const auto& row : dataset.groundtruth) truth_t.push_back(row.t);
  }
  outcome.window = in_tunnel_window(truth_t, truth_station, first_station, last_station);

  eval::MetricsOptions windowed;
  windowed.window = outcome.window;
  for (const std::string& entry : job.methods) {
    // "name" or "name {options}": a YAML map merged into the method's configuration.
    const std::size_t space = entry.find(' ');
    const std::string method = entry.substr(0, space);
    YAML::Node config = method_config(method, dataset, job.vehicle_method_options);
    if (space != std::string::npos) {
      for (const auto& option : YAML::Load(entry.substr(space + 1))) {
        config[option.first.as<std::string>()] = option.second;
      }
    }
    const estimators::RunResult run = estimators::run_method(method, config, dataset, context);
    MethodOutcome m;
    m.method = entry;
    m.in_tunnel = eval::evaluate(run.estimates, dataset.groundtruth, context.road(), windowed);
    m.in_tunnel.per_epoch.clear();
    m.in_tunnel.cdf.clear();
    if (job.keep_series) {
      m.series = eval::evaluate(run.estimates, dataset.groundtruth, context.road()).per_epoch;
    }
    outcome.methods.push_back(std::move(m));
  }

  // Raw wheel speed error (S Fig. 16): wheel reading minus the true speed at its time.
  double sum2 = 0.0;
  const auto& truth = dataset.groundtruth;
  if (truth.size() >= 2) {
    for (const auto& w : dataset.wheel) {
      if (w.t < truth.front().t || w.t > truth.back().t) continue;
      const double e = w.speed - truth_speed_at(truth, w.t);
      if (job.keep_series) {
        outcome.wheel.t.push_back(w.t);
        outcome.wheel.error_mps.push_back(e);
      }
      if (w.t >= outcome.window.first && w.t <= outcome.window.second) {
        sum2 += e * e;
        outcome.wheel.in_tunnel_max_abs_mps =
            std::max(outcome.wheel.in_tunnel_max_abs_mps, std::abs(e));
        ++outcome.wheel.in_tunnel_count;
      }
    }
  }
  if (outcome.wheel.in_tunnel_count > 0) {
    outcome.wheel.in_tunnel_rms_mps =
        std::sqrt(sum2 / static_cast<double>(outcome.wheel.in_tunnel_count));
  }
  return outcome;
}

Spread spread(const std::vector<double>& values) {
  Spread s;
  s.mean = s.min = s.max = std::nan("");
  double sum = 0.0;
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    if (s.count == 0) s.min = s.max = v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
    sum += v;
    ++s.count;
  }
  if (s.count > 0) s.mean = sum / static_cast<double>(s.count);
  return s;
}

report::Series spread_series(const std::string& name, const std::vector<double>& x,
                             const std::vector<Spread>& values) {
  report::Series series;
  series.name = name;
  series.x = x;
  for (const Spread& v : values) {
    series.y.push_back(v.mean);
    series.y_low.push_back(v.min);
    series.y_high.push_back(v.max);
  }
  series.style = report::Series::Style::kPoints;
  return series;
}

report::Series published_series(const std::string& name, const std::vector<double>& x,
                                const std::vector<double>& values) {
  report::Series series;
  series.name = name;
  series.x = x;
  series.y = values;
  series.style = report::Series::Style::kPoints;
  series.published = true;
  return series;
}

}  // namespace tagnav::repro::song
