#include "tagnav/estimators/togashi.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators {
namespace {

// Epochs further ahead than this many intervals are skipped in one step (counted as epochs
// without fix), so a corrupt timestamp far in the future cannot make the loop run for ages.
constexpr double kMaxEpochsPerEvent = 1e5;
// bootstrap_extrapolation: two fixes give a velocity (the fit's slope).
constexpr int kBootstrapExtrapolationFixes = 2;

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}

bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }

Eigen::Vector3d rotate_z(double yaw, const Eigen::Vector3d& v) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

// --- YAML reading -----------------------------------------------------------------------------

std::size_t line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0;
}

template <typename T>
T read_scalar(const YAML::Node& value, const std::string& key, const std::string& source,
              const char* expected) {
  if (!value.IsScalar())
    throw Error(source, line_of(value), key, std::string("expected ") + expected);
  try {
    return value.as<T>();
  } catch (const YAML::Exception&) {
    throw Error(source, line_of(value), key,
                std::string("expected ") + expected + ", got '" + value.Scalar() + "'");
  }
}

using Setter = std::function<void(const YAML::Node&, const std::string&)>;

void read_map(const YAML::Node& node, const std::string& source, const std::string& prefix,
              const std::vector<std::pair<std::string, Setter>>& setters) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) {
    throw Error(source, line_of(node), prefix.empty() ? "togashi" : prefix,
                "expected a YAML map of options");
  }
  for (const auto& entry : node) {
    const std::string key = entry.first.as<std::string>();
    const std::string full_key = prefix.empty() ? key : prefix + "." + key;
    const auto it = std::find_if(setters.begin(), setters.end(),
                                 [&](const auto& setter) { return setter.first == key; });
    if (it == setters.end()) {
      std::string known;
      for (const auto& setter : setters) known += (known.empty() ? "" : ", ") + setter.first;
      throw Error(source, line_of(entry.first), full_key, "unknown option (known: " + known + ")");
    }
    it->second(entry.second, full_key);
  }
}

}  // namespace

// --- Options ----------------------------------------------------------------------------------

void TogashiOptions::validate() const {
  require(positive_finite(estimation_interval_s), "estimation_interval_s", "must be > 0 [s]");
  require(positive_finite(reception_window_s), "reception_window_s", "must be > 0 [s]");
  require(positive_finite(bootstrap_window_s), "bootstrap_window_s", "must be > 0 [s]");
  require(std::isfinite(r1_dbm), "r1_dbm", "must be a finite RSSI");
  require(positive_finite(min_distance_m), "min_distance_m", "must be > 0 [m]");
  require(distance_cutoff_m >= 0.0 && std::isfinite(distance_cutoff_m), "distance_cutoff_m",
          "must be >= 0 [m] (0 = no cut-off)");
  require(positive_finite(min_tag_separation_m), "min_tag_separation_m", "must be > 0 [m]");
  weighting.validate();
  require(min_antennas == 0 || min_antennas >= 2, "min_antennas",
          "must be 0 (all antennas) or >= 2");
  require(positive_finite(max_blend_gap_s), "max_blend_gap_s", "must be > 0 [s]");
  require(positive_finite(track_window_s), "track_window_s", "must be > 0 [s]");
  require(track_min_fixes >= 2, "track_min_fixes", "must be >= 2");
  require(positive_finite(velocity_time_constant_s), "velocity_time_constant_s", "must be > 0 [s]");
  require(recompensation_max_iterations >= 1, "recompensation_max_iterations", "must be >= 1");
  require(positive_finite(recompensation_tolerance_m), "recompensation_tolerance_m",
          "must be > 0 [m]");
  require(lane_sigma_m >= 0.0 && std::isfinite(lane_sigma_m), "lane_sigma_m", "must be >= 0 [m]");
  imu.validate();
}

TogashiOptions TogashiOptions::from_yaml(const YAML::Node& node, const std::string& source) {
  TogashiOptions options;
  auto number = [&](double& target) {
    return [&target, &source](const YAML::Node& value, const std::string& key) {
      target = read_scalar<double>(value, key, source, "a number");
    };
  };
  auto integer = [&](int& target) {
    return [&target, &source](const YAML::Node& value, const std::string& key) {
      target = read_scalar<int>(value, key, source, "an integer");
    };
  };
  auto boolean = [&](bool& target) {
    return [&target, &source](const YAML::Node& value, const std::string& key) {
      target = read_scalar<bool>(value, key, source, "true or false");
    };
  };
  // A key whose value names one of `names` (an enum option); the error lists them.
  auto choice = [&]<typename Enum>(Enum& target, std::vector<std::pair<std::string, Enum>> names) {
    return [&target, &source, names = std::move(names)](const YAML::Node& value,
                                                        const std::string& key) {
      const std::string name = read_scalar<std::string>(value, key, source, "a string");
      std::string expected;
      for (const auto& [known, e] : names) {
        if (known == name) {
          target = e;
          return;
        }
        expected += (expected.empty() ? "'" : " or '") + known + "'";
      }
      throw Error(source, line_of(value), key, "expected " + expected + ", got '" + name + "'");
    };
  };
  auto& imu = options.imu;
  const std::vector<std::pair<std::string, Setter>> imu_setters = {
      {"gravity_mps2", number(imu.gravity_mps2)},
      {"tilt_from_accelerometer", boolean(imu.tilt_from_accelerometer)},
      {"tilt_average_s", number(imu.tilt_average_s)},
      {"history_s", number(imu.history_s)},
      {"max_gap_s", number(imu.max_gap_s)},
      {"max_extrapolation_s", number(imu.max_extrapolation_s)},
  };
  const std::vector<std::pair<std::string, Setter>> setters = {
      {"estimation_interval_s", number(options.estimation_interval_s)},
      {"reception_window_s", number(options.reception_window_s)},
      {"bootstrap_window_s", number(options.bootstrap_window_s)},
      {"r1_dbm", number(options.r1_dbm)},
      {"use_tag_r1", boolean(options.use_tag_r1)},
      {"min_distance_m", number(options.min_distance_m)},
      {"distance_cutoff_m", number(options.distance_cutoff_m)},
      {"min_tag_separation_m", number(options.min_tag_separation_m)},
      {"epsilon_m", number(options.weighting.epsilon_m)},
      {"max_exponent", integer(options.weighting.max_exponent)},
      {"centre_method",
       choice(options.centre_method, {{"antenna-pairs", TogashiCentreMethod::kAntennaPairs},
                                      {"rigid-fit", TogashiCentreMethod::kRigidFit}})},
      {"min_antennas", integer(options.min_antennas)},
      {"dead_reckoning_blend", boolean(options.dead_reckoning_blend)},
      {"max_blend_gap_s", number(options.max_blend_gap_s)},
      {"compensate_displacement", boolean(options.compensate_displacement)},
      {"lever_arm_rotation", boolean(options.lever_arm_rotation)},
      {"track_window_s", number(options.track_window_s)},
      {"track_min_fixes", integer(options.track_min_fixes)},
      {"velocity_source", choice(options.velocity_source,
                                 {{"track", TogashiVelocitySource::kTrack},
                                  {"imu-propagated", TogashiVelocitySource::kImuPropagated}})},
      {"velocity_time_constant_s", number(options.velocity_time_constant_s)},
      {"recompensate_bootstrap", boolean(options.recompensate_bootstrap)},
      {"recompensation_max_iterations", integer(options.recompensation_max_iterations)},
      {"recompensation_tolerance_m", number(options.recompensation_tolerance_m)},
      {"track_compensated_only", boolean(options.track_compensated_only)},
      {"bootstrap_extrapolation", boolean(options.bootstrap_extrapolation)},
      {"require_imu", boolean(options.require_imu)},
      {"lane_sigma_m", number(options.lane_sigma_m)},
      {"imu",
       [&imu_setters, &source](const YAML::Node& value, const std::string& key) {
         read_map(value, source, key, imu_setters);
       }},
  };
  read_map(node, source, "", setters);
  try {
    options.validate();
  } catch (const Error& error) {
    // Point at the offending key's line when the key was given (top level or under imu:).
    std::string field = error.where().field;
    std::size_t line = 0;
    if (node && node.IsMap()) {
      if (node[field]) {
        line = line_of(node[field]);
      } else if (node["imu"] && node["imu"].IsMap() && node["imu"][field]) {
        line = line_of(node["imu"][field]);
        field = "imu." + field;
      }
    }
    throw Error(source, line, field, error.issues().front().message);
  }
  return options;
}

// --- Estimator --------------------------------------------------------------------------------

TogashiEstimator::TogashiEstimator(const EstimatorContext& context, TogashiOptions options)
    : context_(context), options_(std::move(options)), imu_(options_.imu) {
  options_.validate();
  if (context_.meta == nullptr || context_.meta->antennas.empty()) {
    throw Error("dataset.yaml", 0, "antennas", "the togashi method needs the antenna lever arms");
  }
  if (context_.tags == nullptr) {
    throw Error("tags.csv", 0, "tag_id", "the togashi method needs the tag database");
  }
  if (context_.ranging == nullptr && context_.meta->rssi_unit != io::RssiUnit::kDbm) {
    throw Error("dataset.yaml", 0, "rssi_unit",
                "T eq. (1) (free space) needs RSSI in dBm; give a ranging model for this unit");
  }
  lever_arms_ = context_.meta->antennas;
  if (options_.min_antennas > static_cast<int>(lever_arms_.size())) {
    throw Error("", 0, "min_antennas",
                "is " + std::to_string(options_.min_antennas) + " but the vehicle has " +
                    std::to_string(lever_arms_.size()) + " antennas");
  }
}

double TogashiEstimator::distance_from_rssi(double rssi, const site::Tag& tag) const {
  double distance = 0.0;
  if (context_.ranging != nullptr) {
    distance = context_.ranging->distance(rssi);
  } else {
    const double r1 = options_.use_tag_r1 && tag.r1 ? *tag.r1 : options_.r1_dbm;
    distance = std::pow(10.0, (r1 - rssi) / 20.0);  // T eq. (1)
  }
  return std::max(distance, options_.min_distance_m);
}

void TogashiEstimator::ingest(const io::RfidRecord& record) {
  if (record.antenna < 0 || record.antenna >= static_cast<int>(lever_arms_.size())) {
    ++summary_.rejected["unknown_antenna"];
    return;
  }
  if (!std::isfinite(record.rssi)) {
    ++summary_.rejected["invalid_rssi"];
    return;
  }
  const site::Tag* tag = context_.tags->find(record.tag_id);  // T Tab. I line 1
  if (tag == nullptr) {
    ++summary_.rejected["unknown_tag"];
    return;
  }
  const double distance = distance_from_rssi(record.rssi, *tag);
  if (!std::isfinite(distance)) {
    ++summary_.rejected["invalid_distance"];
    return;
  }
  receptions_.push_back(
      Reception{record.t, record.antenna, tag->position_enu, distance, std::log(distance)});
  ++summary_.events_used;
}

void TogashiEstimator::process(const io::Event& event, std::vector<Estimate>& out) {
  const double t = io::event_time(event);
  if (!std::isfinite(t)) {
    ++summary_.rejected["non_finite_time"];
    return;
  }
  if (started_ && t < last_event_t_) {
    ++summary_.rejected["out_of_order"];
    return;
  }
  if (!started_) {
    started_ = true;
    next_epoch_t_ = t + options_.estimation_interval_s;
  }
  // Epoch t_n uses every event with time <= t_n: it runs once a later event arrives.
  const double ahead = (t - next_epoch_t_) / options_.estimation_interval_s;
  if (ahead > kMaxEpochsPerEvent) {
    const double skipped = std::floor(ahead);
    summary_.epochs_without_fix += static_cast<std::size_t>(skipped);
    no_fix_reasons_["input_gap"] += static_cast<std::size_t>(skipped);
    next_epoch_t_ += skipped * options_.estimation_interval_s;
  }
  while (t > next_epoch_t_) {
    run_epoch(next_epoch_t_, out);
    next_epoch_t_ += options_.estimation_interval_s;
  }
  last_event_t_ = t;

  if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    ingest(*rfid);
  } else if (const auto* imu = std::get_if<io::ImuRecord>(&event)) {
    const std::size_t rejected_before = imu_.rejected();
    imu_.add(*imu);
    if (imu_.rejected() != rejected_before) {
      ++summary_.rejected["invalid_imu"];
    } else {
      ++summary_.events_used;
    }
  } else {
    // Wheel speed and compass: valid input that T's method does not use (a gyro/accelerometer
    // only, T Table III), so ignored, not rejected (RunSummary).
    ++summary_.ignored["not used by togashi"];
  }
}

void TogashiEstimator::finish(std::vector<Estimate>& out) {
  if (!started_) return;
  while (next_epoch_t_ <= last_event_t_) {
    run_epoch(next_epoch_t_, out);
    next_epoch_t_ += options_.estimation_interval_s;
  }
}

void TogashiEstimator::no_fix(TogashiEpoch& epoch, const std::string& reason) {
  epoch.fix = false;
  epoch.no_fix_reason = reason;
  ++summary_.epochs_without_fix;
  ++no_fix_reasons_[reason];
  epochs_.push_back(std::move(epoch));
}

bool TogashiEstimator::estimate_motion(double t, Motion& motion, int min_fixes) const {
  // "Velocity at the start of the interval from the filtered track": a fix made from
  // receptions at times s is, before compensation, the weighted mixture of where the antennas
  // were at those times. With U_k the uncompensated fix, T_k the weighted mean reception time
  // and P_k the weighted mean IMU level-frame position P_a(s), a least-squares fit of
  //   U_k - Rz(psi0) [P_k - P_a(t_ref) - V_a(t_ref) (T_k - t_ref)] = p_ref + v_ref (T_k - t_ref)
  // over the recent fixes gives v_ref at t_ref (the latest fix), psi0 being the circular mean
  // of (fix yaw - IMU level-frame yaw). docs/methods/togashi.md, "Displacement".
  std::vector<const TrackFix*> fixes;
  int compensated = 0;
  for (const TrackFix& fix : track_) {
    if (fix.has_imu && fix.t >= t - options_.track_window_s && fix.t < t &&
        imu_.covers(fix.earliest_reception_t, t)) {
      fixes.push_back(&fix);
      compensated += fix.compensated ? 1 : 0;
    }
  }
  if (options_.track_compensated_only && compensated >= options_.track_min_fixes) {
    // Bootstrap fixes lag and their rigid-fit yaw errs by tens of degrees (smeared receptions):
    // once enough compensated fixes exist they alone give v_ref and psi0.
    std::erase_if(fixes, [](const TrackFix* fix) { return !fix->compensated; });
  }
  if (static_cast<int>(fixes.size()) < min_fixes) return false;
  double sin_sum = 0.0;
  double cos_sum = 0.0;
  for (const TrackFix* fix : fixes) {
    const double offset = fix->yaw - imu_.yaw_level(fix->t);
    sin_sum += std::sin(offset);
    cos_sum += std::cos(offset);
  }
  motion.yaw_offset = std::atan2(sin_sum, cos_sum);
  motion.t_ref = fixes.back()->t;
  const ImuDisplacement::LevelIntegrals at_ref = imu_.level_integrals(motion.t_ref);
  const auto track_point = [&](const TrackFix& fix, double tau) -> Eigen::Vector3d {
    const Eigen::Vector3d accel_part =
        fix.mean_level_position - at_ref.position - at_ref.velocity * tau;
    return fix.uncompensated_enu - rotate_z(motion.yaw_offset, accel_part);
  };
  double sum_tau = 0.0;
  double sum_tau2 = 0.0;
  Eigen::Vector3d sum_y = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_tau_y = Eigen::Vector3d::Zero();
  for (const TrackFix* fix : fixes) {
    const double tau = fix->mean_reception_t - motion.t_ref;
    const Eigen::Vector3d y = track_point(*fix, tau);
    sum_tau += tau;
    sum_tau2 += tau * tau;
    sum_y += y;
    sum_tau_y += tau * y;
  }
  const double n = static_cast<double>(fixes.size());
  const double determinant = n * sum_tau2 - sum_tau * sum_tau;
  // Mean reception times must spread (here >= ~1 ms); else the slope is undetermined.
  constexpr double kMinTimeSpread = 1e-6;
  if (!(determinant > kMinTimeSpread * n * n)) return false;
  motion.velocity_ref = (n * sum_tau_y - sum_tau * sum_y) / determinant;
  return motion.velocity_ref.allFinite();
}

Eigen::Vector3d TogashiEstimator::motion_displacement(double s, double t,
                                                      const Motion& motion) const {
  return imu_.displacement(s, t, motion.velocity_ref, motion.t_ref, motion.yaw_offset);
}

bool TogashiEstimator::propagate_velocity(double t, bool have_track, Motion& motion) {
  // T SIII: "The displacements are estimated from the integration of the acceleration data
  // ... transformed ... using the gyro sensor data and direction of gravity." The velocity is
  // carried from epoch to epoch by the level-frame acceleration integral (rotated to ENU by
  // the yaw offset psi0); the track fit, whose velocity is only as good as a few metre-level
  // fixes, corrects it slowly (complementary blend). docs/methods/togashi.md, "Displacement".
  const bool carried =
      have_velocity_ && t - velocity_t_ <= options_.max_blend_gap_s && imu_.covers(velocity_t_, t);
  if (!carried) {
    have_velocity_ = false;
    velocity_corrections_ = 0;
    if (!have_track) return false;
  }
  const double yaw_offset = have_track ? motion.yaw_offset : velocity_yaw_offset_;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  if (carried) {
    velocity = velocity_enu_ + rotate_z(yaw_offset, imu_.velocity_change_level(velocity_t_, t));
  }
  if (have_track) {
    const Eigen::Vector3d track_velocity =
        motion.velocity_ref +
        rotate_z(motion.yaw_offset, imu_.velocity_change_level(motion.t_ref, t));
    // Gain 1/(k+1) first (the running mean of the corrections, so the first one sets the
    // velocity and early ones are not discounted), then the fading memory 1 - exp(-dt/tau).
    const double fading = 1.0 - std::exp(-(t - velocity_t_) / options_.velocity_time_constant_s);
    const double gain =
        carried ? std::max(1.0 / static_cast<double>(velocity_corrections_ + 1), fading) : 1.0;
    velocity += gain * (track_velocity - velocity);
    ++velocity_corrections_;
  }
  if (!velocity.allFinite()) {
    have_velocity_ = false;
    velocity_corrections_ = 0;
    return false;
  }
  have_velocity_ = true;
  velocity_t_ = t;
  velocity_enu_ = velocity;
  velocity_yaw_offset_ = yaw_offset;
  motion.velocity_ref = velocity;
  motion.t_ref = t;
  motion.yaw_offset = yaw_offset;
  return true;
}

void TogashiEstimator::run_epoch(double t, std::vector<Estimate>& out) {
  const std::size_t antenna_count = lever_arms_.size();
  TogashiEpoch epoch;
  epoch.t = t;
  epoch.signals_per_antenna.assign(antenna_count, 0);
  epoch.antenna_valid.assign(antenna_count, false);
  epoch.antenna_enu.assign(antenna_count, Eigen::Vector3d::Zero());

  // Re-compensating the bootstrap re-solves fixes up to track_window_s old with the full
  // reception window, so their receptions are kept that much longer.
  const double longest_window = std::max(options_.reception_window_s, options_.bootstrap_window_s) +
                                (options_.recompensate_bootstrap ? options_.track_window_s : 0.0);
  while (!receptions_.empty() && receptions_.front().t <= t - longest_window)
    receptions_.pop_front();
  while (!track_.empty() && track_.front().t < t - options_.track_window_s) track_.pop_front();

  Motion motion;
  bool tracking = false;
  if (options_.compensate_displacement) {
    bool have_track = estimate_motion(t, motion, options_.track_min_fixes);
    if (have_track && options_.recompensate_bootstrap &&
        options_.velocity_source == TogashiVelocitySource::kTrack) {
      epoch.recompensation_iterations =
          recompensate_bootstrap_fixes(t, motion, epoch.recompensation_change_m);
    }
    tracking = options_.velocity_source == TogashiVelocitySource::kTrack
                   ? have_track
                   : propagate_velocity(t, have_track, motion);
  }
  epoch.bootstrap = options_.compensate_displacement && !tracking;
  const double window = epoch.bootstrap ? options_.bootstrap_window_s : options_.reception_window_s;
  if (options_.require_imu && !imu_.covers(t, t)) {
    no_fix(epoch, "no_imu");
    return;
  }
  if (tracking && imu_.covers(t - options_.reception_window_s, t)) {
    epoch.window_displacement_enu = motion_displacement(t - options_.reception_window_s, t, motion);
    epoch.has_window_displacement = true;
  }

  const FixSolution solution = solve_fix(t, window, tracking, motion, epoch);
  if (!solution.ok) {
    no_fix(epoch, solution.reason);
    return;
  }

  // T eq. (6)-(7): blend with the dead-reckoned previous final position. A final position
  // made without a track (bootstrap) lags by the reception age, so the blend restarts (eq. 6).
  Eigen::Vector3d final_position = solution.centre;
  Motion extrapolation;
  if (epoch.bootstrap && options_.bootstrap_extrapolation &&
      estimate_motion(t, extrapolation, kBootstrapExtrapolationFixes) &&
      imu_.covers(solution.track_fix.mean_reception_t, t)) {
    // A bootstrap fix is, uncompensated, where the car was at the weighted mean reception
    // time T_k (~ half the bootstrap window ago): carried to t_n with a velocity fitted on
    // the fixes so far (too few for eq. (2), enough to undo most of the lag).
    final_position = solution.centre +
                     motion_displacement(solution.track_fix.mean_reception_t, t, extrapolation);
    epoch.bootstrap_extrapolated = true;
  }
  if (options_.dead_reckoning_blend && have_final_ && final_tracking_ && tracking &&
      t - final_t_ <= options_.max_blend_gap_s && imu_.covers(final_t_, t)) {
    const Eigen::Vector3d displacement = motion_displacement(final_t_, t, motion);
    final_position = togashi::blend_with_dead_reckoning(solution.centre, final_enu_, displacement);
  }

  Estimate estimate;
  estimate.t = t;
  estimate.position = final_position;
  estimate.has_yaw = true;
  estimate.yaw = solution.yaw;
  if (tracking) {
    Eigen::Vector3d velocity =
        motion.velocity_ref +
        rotate_z(motion.yaw_offset, imu_.velocity_change_level(motion.t_ref, t));
    estimate.has_velocity = true;
    estimate.velocity = velocity.head<2>();
  }
  estimate.signals_used = solution.signals_used;
  if (context_.road != nullptr) {
    const LaneRecognition lane =
        recognise_lane(*context_.road, final_position, options_.lane_sigma_m);
    estimate.lane = lane.lane;
    estimate.lane_prob = lane.lane >= 0 ? lane.probability : 0.0;
  }
  out.push_back(estimate);
  ++summary_.epochs;

  track_.push_back(solution.track_fix);
  have_final_ = true;
  final_tracking_ = tracking;
  final_t_ = t;
  final_enu_ = final_position;
  epoch.fix = true;
  epoch.fix_enu = solution.centre;
  epoch.final_enu = final_position;
  epochs_.push_back(std::move(epoch));
}

int TogashiEstimator::recompensate_bootstrap_fixes(double t, Motion& motion,
                                                   double& last_change_m) {
  // The first track is fitted on bootstrap fixes (receptions uncompensated, smeared over the
  // bootstrap window): its velocity errs by ~1.5 m/s sideways on T's drives, and eq. (2) turns
  // that into metres for 3 s old receptions. Solve those epochs again with eq. (2) and the
  // track's velocity over the full reception window, refit, and repeat to the fixed point
  // v -> fixes -> track -> v. Only data up to t is used (the epochs are older than t).
  last_change_m = 0.0;
  std::vector<std::size_t> targets;
  for (std::size_t k = 0; k < track_.size(); ++k) {
    if (!track_[k].compensated && !track_[k].recompensation_tried) targets.push_back(k);
  }
  if (targets.empty()) return 0;
  const double window = options_.reception_window_s;
  // Convergence measure: eq. (2)'s displacement over the window changes, to first order, by
  // window x the change of the velocity at t.
  const auto velocity_at = [&](const Motion& m) -> Eigen::Vector3d {
    Eigen::Vector3d v =
        m.velocity_ref + rotate_z(m.yaw_offset, imu_.velocity_change_level(m.t_ref, t));
    return v;
  };
  const std::vector<TrackFix> original = [&] {
    std::vector<TrackFix> copy;
    for (const std::size_t k : targets) copy.push_back(track_[k]);
    return copy;
  }();
  int iterations = 0;
  bool converged = false;
  while (iterations < options_.recompensation_max_iterations && !converged) {
    ++iterations;
    bool any_solved = false;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      TogashiEpoch scratch;
      scratch.signals_per_antenna.assign(lever_arms_.size(), 0);
      scratch.antenna_valid.assign(lever_arms_.size(), false);
      scratch.antenna_enu.assign(lever_arms_.size(), Eigen::Vector3d::Zero());
      const FixSolution solution = solve_fix(original[i].t, window, true, motion, scratch);
      if (solution.ok && solution.track_fix.has_imu) {
        track_[targets[i]] = solution.track_fix;
        any_solved = true;
      } else {
        track_[targets[i]] = original[i];
      }
    }
    Motion next;
    if (!any_solved || !estimate_motion(t, next, options_.track_min_fixes)) {
      // Keep the bootstrap fixes and the motion fitted on them (the fit run_epoch made from
      // these same fixes, so it exists).
      for (std::size_t i = 0; i < targets.size(); ++i) track_[targets[i]] = original[i];
      Motion bootstrap_motion;
      if (estimate_motion(t, bootstrap_motion, options_.track_min_fixes)) motion = bootstrap_motion;
      break;
    }
    last_change_m = window * (velocity_at(next) - velocity_at(motion)).head<2>().norm();
    motion = next;
    converged = last_change_m < options_.recompensation_tolerance_m;
  }
  for (const std::size_t k : targets) track_[k].recompensation_tried = true;
  return iterations;
}

TogashiEstimator::FixSolution TogashiEstimator::solve_fix(double t, double window, bool tracking,
                                                          const Motion& motion,
                                                          TogashiEpoch& epoch) const {
  const std::size_t antenna_count = lever_arms_.size();
  FixSolution solution;
  // Per antenna: virtual tag positions (T eq. (2)) and what the track fit needs.
  struct Signal {
    Eigen::Vector3d position;        ///< virtual tag position P_h
    double distance;                 ///< d_h
    double log_distance;             ///< ln d_h
    double reception_t;              ///< s_h
    Eigen::Vector3d compensation;    ///< displacement added to Q_h
    Eigen::Vector3d level_position;  ///< IMU P_a(s_h), zero without IMU
  };
  std::vector<std::vector<Signal>> signals(antenna_count);
  std::size_t in_window = 0;
  bool all_have_imu = true;
  const double yaw_level_now = tracking ? imu_.yaw_level(t) : 0.0;  // once per epoch
  const bool rotate_arms = tracking && options_.lever_arm_rotation;
  std::vector<Eigen::Vector3d> arm_now(rotate_arms ? antenna_count : 0);
  for (std::size_t r = 0; r < arm_now.size(); ++r)
    arm_now[r] = rotate_z(motion.yaw_offset + yaw_level_now, lever_arms_[r]);
  // One packet is received by several antennas at the same s_h (receptions are in time
  // order): the IMU quantities at s_h are computed once per distinct reception time.
  struct AtReceptionTime {
    double t = std::numeric_limits<double>::quiet_NaN();
    bool covered = false;
    Eigen::Vector3d centre_displacement = Eigen::Vector3d::Zero();  ///< v(s_h, t_n)
    ImuDisplacement::LevelIntegrals level;                          ///< V_a, P_a at s_h
    double cos_yaw = 1.0;                                           ///< ENU yaw at s_h
    double sin_yaw = 0.0;
  } at;
  bool have_epoch_integrals = false;  // at t_n and t_ref, once the first reception needs them
  ImuDisplacement::LevelIntegrals at_epoch;
  ImuDisplacement::LevelIntegrals at_ref;
  // Receptions are in time order: start at the first one inside (t - window, t].
  const auto first =
      std::upper_bound(receptions_.begin(), receptions_.end(), t - window,
                       [](double time, const Reception& reception) { return time < reception.t; });
  for (auto it = first; it != receptions_.end() && it->t <= t; ++it) {
    const Reception& reception = *it;
    ++in_window;
    if (!(reception.t == at.t)) {
      at.t = reception.t;
      at.covered = imu_.covers(reception.t, t);
      at.level = at.covered ? imu_.level_integrals(reception.t) : ImuDisplacement::LevelIntegrals{};
      if (tracking && at.covered) {
        // T eq. (2) moves the tag with the car: the tag keeps the offset it had from the
        // antenna at reception, P_h = Q_h + (x(t_n) - x(s_h)). The paper writes
        // Q_h - v(s_h, t_n); with v(t_{n-1}, t_n) the forward displacement in eq. (7), that
        // sign only holds if v in eq. (2) points backwards in time (docs/methods/togashi.md,
        // "Errata").
        // covers(s_h, t_n) and the track's covers(t_ref, t_n) cover all three times.
        if (!have_epoch_integrals) {
          at_epoch = imu_.level_integrals(t);
          at_ref = imu_.level_integrals(motion.t_ref);
          have_epoch_integrals = true;
        }
        at.centre_displacement = ImuDisplacement::displacement_from(
            at.level, at_epoch, at_ref, reception.t, t, motion.velocity_ref, motion.yaw_offset);
        if (rotate_arms) {
          const double yaw_then = motion.yaw_offset + imu_.yaw_level(reception.t);
          at.cos_yaw = std::cos(yaw_then);
          at.sin_yaw = std::sin(yaw_then);
        }
      }
    }
    const bool covered = at.covered;
    if ((options_.require_imu || tracking) && !covered) continue;
    if (options_.distance_cutoff_m > 0.0 && reception.distance_m > options_.distance_cutoff_m) {
      ++epoch.beyond_cutoff;  // T Fig. 10
      continue;
    }
    Eigen::Vector3d displacement = Eigen::Vector3d::Zero();
    if (tracking) {
      displacement = at.centre_displacement;
      if (rotate_arms) {
        // Each antenna's own displacement in a turn: (R(psi(t_n)) - R(psi(s_h))) b_r.
        const auto antenna = static_cast<std::size_t>(reception.antenna);
        const Eigen::Vector3d& arm = lever_arms_[antenna];
        const Eigen::Vector3d arm_then(at.cos_yaw * arm.x() - at.sin_yaw * arm.y(),
                                       at.sin_yaw * arm.x() + at.cos_yaw * arm.y(), arm.z());
        displacement += arm_now[antenna] - arm_then;
      }
    }
    all_have_imu = all_have_imu && covered;
    signals[static_cast<std::size_t>(reception.antenna)].push_back(
        Signal{reception.tag_enu + displacement, reception.distance_m, reception.log_distance,
               reception.t, displacement, at.level.position});
  }
  if (in_window == 0) {
    solution.reason = "no_signals";
    return solution;
  }

  // Per antenna: eq. (3) for every pair, eq. (4) over the pairs.
  std::vector<Eigen::Vector3d> points;
  std::vector<double> log_products;
  std::vector<std::pair<std::size_t, std::size_t>> pair_signals;
  std::vector<double> weights;
  std::vector<Eigen::Vector3d> valid_antennas;
  std::vector<Eigen::Vector3d> valid_arms;
  Eigen::Vector3d compensation_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d level_position_sum = Eigen::Vector3d::Zero();
  double reception_t_sum = 0.0;
  double earliest_reception_t = t;
  int signals_used = 0;
  for (std::size_t r = 0; r < antenna_count; ++r) {
    const std::vector<Signal>& mine = signals[r];
    epoch.signals_per_antenna[r] = static_cast<int>(mine.size());
    if (mine.size() < 2) continue;
    points.clear();
    log_products.clear();
    pair_signals.clear();
    for (std::size_t a = 0; a < mine.size(); ++a) {
      for (std::size_t b = a + 1; b < mine.size(); ++b) {
        const togashi::PairPoint pair =
            togashi::pairwise_point(mine[a].position, mine[a].distance, mine[b].position,
                                    mine[b].distance, options_.min_tag_separation_m);
        if (pair.status != togashi::PairStatus::kOk) {
          ++epoch.pairs_rejected;
          continue;
        }
        points.push_back(pair.point);
        log_products.push_back(mine[a].log_distance + mine[b].log_distance);
        pair_signals.emplace_back(a, b);
      }
    }
    epoch.pairs += points.size();
    if (points.empty()) continue;
    const togashi::WeightingResult weighted =
        togashi::dynamic_weighting(points, log_products, options_.weighting, &weights);
    if (!weighted.valid || !weighted.point.allFinite()) continue;
    epoch.antenna_valid[r] = true;
    epoch.antenna_enu[r] = weighted.point;
    epoch.max_exponent_reached = std::max(epoch.max_exponent_reached, weighted.exponent);
    valid_antennas.push_back(weighted.point);
    valid_arms.push_back(lever_arms_[r]);
    signals_used += static_cast<int>(mine.size());
    // Z moves with a common shift of its two tags, so X' moves with the weighted mean shift.
    for (std::size_t i = 0; i < weights.size(); ++i) {
      const Signal& sa = mine[pair_signals[i].first];
      const Signal& sb = mine[pair_signals[i].second];
      compensation_sum += weights[i] * 0.5 * (sa.compensation + sb.compensation);
      level_position_sum += weights[i] * 0.5 * (sa.level_position + sb.level_position);
      reception_t_sum += weights[i] * 0.5 * (sa.reception_t + sb.reception_t);
    }
    for (const Signal& signal : mine)
      earliest_reception_t = std::min(earliest_reception_t, signal.reception_t);
  }

  const std::size_t required =
      options_.min_antennas == 0 ? antenna_count : static_cast<std::size_t>(options_.min_antennas);
  if (valid_antennas.size() < required || valid_antennas.size() < 2) {
    const bool any_pair =
        std::any_of(epoch.signals_per_antenna.begin(), epoch.signals_per_antenna.end(),
                    [](int count) { return count >= 2; });
    solution.reason = any_pair ? "antennas_without_position" : "too_few_signals";
    return solution;
  }

  // T eq. (5): vehicle centre; the rigid fit always gives the yaw for the track.
  const togashi::CentreResult rigid = togashi::centre_from_rigid_fit(valid_antennas, valid_arms);
  const togashi::CentreResult centre =
      options_.centre_method == TogashiCentreMethod::kRigidFit
          ? rigid
          : togashi::centre_from_antenna_pairs(valid_antennas, valid_arms);
  if (!centre.valid || !rigid.valid || !centre.centre.allFinite()) {
    solution.reason = "degenerate_antenna_geometry";
    return solution;
  }

  const double antennas_used = static_cast<double>(valid_antennas.size());
  TrackFix& track_fix = solution.track_fix;
  track_fix.t = t;
  track_fix.has_imu = all_have_imu && imu_.covers(earliest_reception_t, t);
  track_fix.uncompensated_enu = centre.centre - compensation_sum / antennas_used;
  track_fix.mean_reception_t = reception_t_sum / antennas_used;
  track_fix.mean_level_position = level_position_sum / antennas_used;
  track_fix.earliest_reception_t = earliest_reception_t;
  track_fix.yaw = rigid.yaw;
  track_fix.compensated = tracking;
  solution.ok = true;
  solution.centre = centre.centre;
  solution.yaw = centre.yaw;
  solution.signals_used = signals_used;
  return solution;
}

std::unique_ptr<Estimator> make_togashi_estimator(const EstimatorContext& context,
                                                  const YAML::Node& config) {
  return std::make_unique<TogashiEstimator>(context, TogashiOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
