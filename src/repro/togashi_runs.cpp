// One drive of a T experiment: simulate once, run every `togashi` configuration on it, score.
#include "tagnav/repro/togashi_runs.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/estimators/togashi.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro::togashi {
namespace {

// T §IV-A: one estimate per second; the received-signal count is taken per estimation.
constexpr double kEstimationIntervalS = 1.0;
// Readings of one decoded packet carry the same time stamp at every antenna (docs/simulator.md,
// "Medium access"); readings closer than this are the same packet.
constexpr double kSamePacketS = 1e-9;
// Epoch times of the estimator and of the evaluation are matched to this [s].
constexpr double kTimeMatchS = 1e-6;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

std::string course_name(Course course) { return course == Course::kMain ? "main" : "back"; }

std::string preset_name(const Drive& drive) {
  // scenarios/make_presets.py spacing_tag(): "%g" with '.' -> 'p'.
  char text[32];
  std::snprintf(text, sizeof text, "%g", drive.spacing_m);
  std::string tag(text);
  std::replace(tag.begin(), tag.end(), '.', 'p');
  return "togashi_" + course_name(drive.course) + "_" + tag;
}

sim::Scenario without_noise(sim::Scenario scenario) {
  sim::ChannelOptions& c = scenario.channel;
  c.r1_spread_db = 0.0;
  c.shadowing_sigma_db = 0.0;
  c.fading = sim::FadingModel::kNone;
  c.quantisation_step = 0.0;
  c.air_time_s = 0.0;
  c.dead_tag_fraction = 0.0;
  c.outlier_probability = 0.0;
  c.outages.clear();
  c.outage_rate_per_min = 0.0;
  sim::ImuOptions& imu = scenario.sensors.imu;
  imu.accel_noise_mps2 = 0.0;
  imu.gyro_noise_radps = 0.0;
  imu.accel_bias_mps2 = 0.0;
  imu.accel_bias_walk_mps2_per_sqrt_s = 0.0;
  imu.gyro_bias_radps = 0.0;
  imu.gyro_bias_walk_radps_per_sqrt_s = 0.0;
  return scenario;
}

sim::Scenario drive_scenario(const Drive& drive) {
  sim::Scenario scenario = preset_scenario(preset_name(drive));
  return drive.noise_free ? without_noise(std::move(scenario)) : scenario;
}

io::Dataset keep_antennas(const io::Dataset& dataset, const std::vector<int>& antennas) {
  io::Dataset out;
  out.meta = dataset.meta;
  out.tags = dataset.tags;
  out.imu = dataset.imu;
  out.wheel = dataset.wheel;
  out.compass = dataset.compass;
  out.groundtruth = dataset.groundtruth;
  out.meta.antennas.clear();
  std::vector<int> new_index(dataset.meta.antennas.size(), -1);
  for (std::size_t i = 0; i < antennas.size(); ++i) {
    const int a = antennas[i];
    if (a < 0 || a >= static_cast<int>(dataset.meta.antennas.size()) ||
        new_index[static_cast<std::size_t>(a)] >= 0) {
      throw Error("", 0, "antennas",
                  "antenna " + std::to_string(a) + " is out of range or given twice");
    }
    new_index[static_cast<std::size_t>(a)] = static_cast<int>(i);
    out.meta.antennas.push_back(dataset.meta.antennas[static_cast<std::size_t>(a)]);
  }
  out.rfid.reserve(dataset.rfid.size());
  for (const io::RfidRecord& record : dataset.rfid) {
    if (record.antenna < 0 || record.antenna >= static_cast<int>(new_index.size())) continue;
    const int index = new_index[static_cast<std::size_t>(record.antenna)];
    if (index < 0) continue;
    io::RfidRecord kept = record;
    kept.antenna = index;
    out.rfid.push_back(kept);
  }
  return out;
}

int packets_in_interval(const io::Dataset& dataset, double t, double interval_s) {
  // rfid is time-ordered (dataset format v1): binary search the interval, then count distinct
  // (time, tag) pairs.
  const auto begin =
      std::upper_bound(dataset.rfid.begin(), dataset.rfid.end(), t - interval_s,
                       [](double time, const io::RfidRecord& record) { return time < record.t; });
  const auto end =
      std::upper_bound(begin, dataset.rfid.end(), t,
                       [](double time, const io::RfidRecord& record) { return time < record.t; });
  std::set<std::pair<long long, io::TagId>> packets;
  for (auto it = begin; it != end; ++it) {
    packets.emplace(std::llround(it->t / kSamePacketS), it->tag_id);
  }
  return static_cast<int>(packets.size());
}

RunResult run_config(const io::Dataset& dataset, const RunConfig& config) {
  estimators::TogashiOptions options;  // the estimator's documented defaults
  options.estimation_interval_s = kEstimationIntervalS;
  options.distance_cutoff_m = config.cutoff_m;

  // 4 antennas = the first four of corners_midsides8, which are its corners (T Tab. IV note a).
  const bool all_antennas = config.antennas == static_cast<int>(dataset.meta.antennas.size());
  io::Dataset subset;
  if (!all_antennas) {
    std::vector<int> first(static_cast<std::size_t>(config.antennas));
    std::iota(first.begin(), first.end(), 0);
    subset = keep_antennas(dataset, first);
  }
  const io::Dataset& used = all_antennas ? dataset : subset;

  const estimators::DatasetContext context(used, nullptr);
  estimators::TogashiEstimator estimator(context.context(), options);
  const estimators::RunResult run = estimators::run_estimator(estimator, used, context.road());

  eval::MetricsOptions all;
  all.expected_interval_s = kEstimationIntervalS;
  const eval::Metrics metrics =
      eval::evaluate(run.estimates, used.groundtruth, context.road(), all);
  eval::MetricsOptions ends = all;
  ends.exclude_ends = true;  // T §IV-A: "excluding the first and last values"
  const eval::Metrics scored =
      eval::evaluate(run.estimates, used.groundtruth, context.road(), ends);

  RunResult result;
  result.epochs = estimator.epochs().size();
  result.fixes = run.estimates.size();
  result.scored = scored.horizontal.count;
  if (result.scored > 0) {
    result.mean_error_m = scored.horizontal.mean;
    result.max_error_m = scored.horizontal.max;
    result.lane_rate = scored.lane_rate;
    result.lateral_abs_m = scored.lateral_abs.mean;
    result.along_bias_m = scored.along_bias_m;
  }
  std::map<long long, double> error_at;
  for (const eval::EpochError& epoch : metrics.per_epoch)
    error_at[std::llround(epoch.t / kTimeMatchS)] = epoch.horizontal_m;
  const double first_t = run.estimates.empty() ? 0.0 : run.estimates.front().t;
  const double last_t = run.estimates.empty() ? 0.0 : run.estimates.back().t;
  for (const estimators::TogashiEpoch& epoch : estimator.epochs()) {
    EpochResult row;
    row.t = epoch.t;
    row.packets = packets_in_interval(dataset, epoch.t, kEstimationIntervalS);
    const auto it = error_at.find(std::llround(epoch.t / kTimeMatchS));
    row.fix = epoch.fix && it != error_at.end();
    if (row.fix) {
      row.error_m = it->second;
      row.end =
          std::abs(epoch.t - first_t) < kTimeMatchS || std::abs(epoch.t - last_t) < kTimeMatchS;
    }
    result.timeline.push_back(row);
  }
  return result;
}

DriveResult run_scenario(const sim::Scenario& scenario, std::uint64_t seed,
                         const std::vector<RunConfig>& configs) {
  DriveResult result;
  const auto simulate_start = std::chrono::steady_clock::now();
  const io::Dataset dataset = sim::simulate(scenario, seed);
  result.simulate_s = seconds_since(simulate_start);
  result.readings = dataset.rfid.size();

  const auto estimate_start = std::chrono::steady_clock::now();
  for (const RunConfig& config : configs) {
    if (config.antennas < 2 || config.antennas > static_cast<int>(dataset.meta.antennas.size())) {
      throw Error(scenario.source, 0, "antennas",
                  "a run needs 2.." + std::to_string(dataset.meta.antennas.size()) +
                      " antennas, got " + std::to_string(config.antennas));
    }
    result.runs.push_back(run_config(dataset, config));
  }
  result.estimate_s = seconds_since(estimate_start);

  const double t0 = dataset.imu.empty() ? 0.0 : dataset.imu.front().t;
  const double t1 = dataset.imu.empty() ? 0.0 : dataset.imu.back().t;
  for (double t = t0 + kEstimationIntervalS; t <= t1 + kTimeMatchS; t += kEstimationIntervalS)
    result.packets_per_s.push_back(packets_in_interval(dataset, t, kEstimationIntervalS));
  return result;
}

DriveResult run_drive(const Drive& drive, std::uint64_t seed,
                      const std::vector<RunConfig>& configs) {
  return run_scenario(drive_scenario(drive), seed, configs);
}

}  // namespace tagnav::repro::togashi
