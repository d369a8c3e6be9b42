#include "tagnav/estimators/song_common.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/filter/detail.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators::song {
namespace {

// T Table V: about -70 dBm at 1 m, the log-distance default on dBm datasets.
constexpr double kDefaultR1Dbm = -70.0;

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}
bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }
bool non_negative_finite(double value) { return value >= 0.0 && std::isfinite(value); }

// Epochs further ahead than this are counted without fix in one go, so a corrupt timestamp
// far in the future cannot make the output loop run for ages.
constexpr long long kMaxEpochsPerEvent = 100000;
// Recent ranges older than this are dropped from the auto-init / multilateration buffer.
constexpr double kRecentHorizonS = 10.0;
// Wheel speeds beyond this are physically absurd for a road vehicle (SPEC §7: 300 m/s).
constexpr double kMaxWheelSpeedMps = 100.0;

}  // namespace

// --- options ----------------------------------------------------------------------------------

void MotionNoise::validate() const {
  require(non_negative_finite(accel_sigma_mps2), "process_noise.accel_sigma_mps2", "expected >= 0");
  require(non_negative_finite(gyro_sigma_radps), "process_noise.gyro_sigma_radps", "expected >= 0");
  require(non_negative_finite(q_position_m2ps), "process_noise.q_position_m2ps", "expected >= 0");
  require(non_negative_finite(q_velocity_m2ps3), "process_noise.q_velocity_m2ps3", "expected >= 0");
  require(non_negative_finite(q_yaw_rad2ps), "process_noise.q_yaw_rad2ps", "expected >= 0");
  require(q_position_m2ps > 0.0 && q_velocity_m2ps3 > 0.0 && q_yaw_rad2ps > 0.0, "process_noise",
          "expected q_position_m2ps, q_velocity_m2ps3 and q_yaw_rad2ps > 0 (Q must be "
          "positive-definite)");
}

void MultilaterationOptions::validate() const {
  require(max_iterations >= 0 && max_iterations <= 1000, "max_iterations", "expected 0..1000");
  require(positive_finite(tolerance_m), "tolerance_m", "expected > 0");
}

void RangingOptions::validate() const {
  require(!r1 || std::isfinite(*r1), "ranging.r1", "expected a finite RSSI at 1 m");
  require(positive_finite(exponent), "ranging.exponent", "expected a path-loss exponent > 0");
  require(positive_finite(range_sigma_m), "ranging.range_sigma_m", "expected > 0 [m]");
  require(non_negative_finite(min_range_m), "ranging.min_range_m", "expected >= 0 [m]");
  require(positive_finite(max_range_m) && max_range_m > min_range_m, "ranging.max_range_m",
          "expected > min_range_m [m]");
}

void InitialState::validate() const {
  require(!position || position->allFinite(), "initial.position", "expected finite [x, y] [m]");
  require(velocity.allFinite(), "initial.velocity", "expected finite [ve, vn] [m/s]");
  require(!yaw || std::isfinite(*yaw), "initial.yaw", "expected a finite yaw [rad]");
  require(positive_finite(sigma_position_m), "initial.sigma_position_m", "expected > 0 [m]");
  require(positive_finite(sigma_velocity_mps), "initial.sigma_velocity_mps", "expected > 0 [m/s]");
  require(positive_finite(sigma_yaw_rad), "initial.sigma_yaw_rad", "expected > 0 [rad]");
  require(positive_finite(init_window_s), "initial.init_window_s", "expected > 0 [s]");
}

void CommonOptions::validate() const {
  require(positive_finite(output_rate_hz) && output_rate_hz <= 1000.0, "output_rate_hz",
          "expected an output rate in (0, 1000] Hz");
  require(gate_probability >= 0.0 && gate_probability < 1.0, "gate_probability",
          "expected a probability in [0, 1) (0 = no gating)");
  require(positive_finite(imu_timeout_s), "imu_timeout_s", "expected > 0 [s]");
  require(std::isfinite(geometry.vehicle_height_m), "geometry.vehicle_height_m",
          "expected finite [m]");
  ranging.validate();
  initial.validate();
}

// --- YAML -------------------------------------------------------------------------------------

struct OptionReader::Impl {
  YAML::Node node;
  std::string prefix;
  std::set<std::string> known;

  [[nodiscard]] std::size_t line_of(const YAML::Node& n) const {
    const YAML::Mark mark = n.Mark();
    return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0;
  }
  [[nodiscard]] YAML::Node get(const char* key) {
    known.insert(key);
    if (!node || !node.IsMap()) return YAML::Node();
    return node[key];
  }
  [[noreturn]] void fail(const YAML::Node& value, const char* key,
                         const std::string& expected) const {
    std::string got;
    if (value.IsScalar()) got = ", got '" + value.Scalar() + "'";
    throw Error("", line_of(value), prefix + key, "expected " + expected + got);
  }
  double number(const YAML::Node& value, const char* key) const {
    if (!value.IsScalar()) fail(value, key, "a number");
    try {
      const double number = value.as<double>();
      if (!std::isfinite(number)) fail(value, key, "a finite number");
      return number;
    } catch (const YAML::Exception&) {
      fail(value, key, "a number");
    }
  }
};

OptionReader::OptionReader(const YAML::Node& node, std::string prefix)
    : impl_(std::make_unique<Impl>()) {
  impl_->node = node;
  impl_->prefix = std::move(prefix);
  if (node && !node.IsNull() && !node.IsMap()) {
    throw Error("", impl_->line_of(node), impl_->prefix.empty() ? "config" : impl_->prefix,
                "expected a YAML map of options");
  }
}

OptionReader::~OptionReader() = default;

void OptionReader::read(const char* key, double& value) {
  const YAML::Node node = impl_->get(key);
  if (node && !node.IsNull()) value = impl_->number(node, key);
}

void OptionReader::read(const char* key, std::optional<double>& value) {
  const YAML::Node node = impl_->get(key);
  if (node && !node.IsNull()) value = impl_->number(node, key);
}

void OptionReader::read(const char* key, int& value) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  const double number = impl_->number(node, key);
  if (number != std::floor(number) || std::abs(number) > 1e9) impl_->fail(node, key, "an integer");
  value = static_cast<int>(number);
}

void OptionReader::read(const char* key, bool& value) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  try {
    if (!node.IsScalar()) impl_->fail(node, key, "true or false");
    value = node.as<bool>();
  } catch (const YAML::Exception&) {
    impl_->fail(node, key, "true or false");
  }
}

void OptionReader::read(const char* key, Eigen::Vector2d& value) {
  std::optional<Eigen::Vector2d> optional;
  read(key, optional);
  if (optional) value = *optional;
}

void OptionReader::read(const char* key, std::optional<Eigen::Vector2d>& value) {
  const YAML::Node node = impl_->get(key);
  if (!node || node.IsNull()) return;
  if (!node.IsSequence() || node.size() != 2) impl_->fail(node, key, "a list of two numbers");
  value = Eigen::Vector2d(impl_->number(node[0], key), impl_->number(node[1], key));
}

OptionReader OptionReader::child(const char* key) {
  const YAML::Node node = impl_->get(key);
  return OptionReader(node ? node : YAML::Node(), impl_->prefix + key + ".");
}

void OptionReader::finish() const {
  if (!impl_->node || !impl_->node.IsMap()) return;
  for (const auto& entry : impl_->node) {
    const std::string key = entry.first.as<std::string>();
    if (impl_->known.count(key) == 0) {
      std::string known;
      for (const auto& k : impl_->known) known += (known.empty() ? "" : ", ") + k;
      throw Error("", impl_->line_of(entry.first), impl_->prefix + key,
                  "unknown option (known: " + known + ")");
    }
  }
}

void OptionReader::read_common(CommonOptions& common) {
  read("output_rate_hz", common.output_rate_hz);
  read("sequential_updates", common.sequential_updates);
  read("gate_probability", common.gate_probability);
  read("imu_timeout_s", common.imu_timeout_s);
  {
    OptionReader r = child("ranging");
    r.read("r1", common.ranging.r1);
    r.read("exponent", common.ranging.exponent);
    r.read("sigma_from_model", common.ranging.sigma_from_model);
    r.read("range_sigma_m", common.ranging.range_sigma_m);
    r.read("min_range_m", common.ranging.min_range_m);
    r.read("max_range_m", common.ranging.max_range_m);
    r.finish();
  }
  {
    OptionReader g = child("geometry");
    g.read("vehicle_height_m", common.geometry.vehicle_height_m);
    g.read("horizontal", common.geometry.horizontal);
    g.finish();
  }
  {
    OptionReader i = child("initial");
    i.read("position", common.initial.position);
    i.read("velocity", common.initial.velocity);
    i.read("yaw", common.initial.yaw);
    i.read("sigma_position_m", common.initial.sigma_position_m);
    i.read("sigma_velocity_mps", common.initial.sigma_velocity_mps);
    i.read("sigma_yaw_rad", common.initial.sigma_yaw_rad);
    i.read("init_window_s", common.initial.init_window_s);
    i.finish();
  }
}

void OptionReader::read_sensor_noise(double& wheel_sigma_mps, double& compass_sigma_rad,
                                     double& nonholonomic_sigma_mps) {
  read("wheel_sigma_mps", wheel_sigma_mps);
  read("compass_sigma_rad", compass_sigma_rad);
  read("nonholonomic_sigma_mps", nonholonomic_sigma_mps);
}

void validate_sensor_noise(double wheel_sigma_mps, double compass_sigma_rad,
                           double nonholonomic_sigma_mps) {
  if (!(wheel_sigma_mps > 0.0) || !std::isfinite(wheel_sigma_mps)) {
    throw Error("", 0, "wheel_sigma_mps", "expected > 0 [m/s]");
  }
  if (!(compass_sigma_rad > 0.0) || !std::isfinite(compass_sigma_rad)) {
    throw Error("", 0, "compass_sigma_rad", "expected > 0 [rad]");
  }
  if (!(nonholonomic_sigma_mps >= 0.0) || !std::isfinite(nonholonomic_sigma_mps)) {
    throw Error("", 0, "nonholonomic_sigma_mps", "expected >= 0 [m/s] (0 = off)");
  }
}

void OptionReader::read_motion_noise(MotionNoise& noise) {
  OptionReader q = child("process_noise");
  q.read("accel_sigma_mps2", noise.accel_sigma_mps2);
  q.read("gyro_sigma_radps", noise.gyro_sigma_radps);
  q.read("q_position_m2ps", noise.q_position_m2ps);
  q.read("q_velocity_m2ps3", noise.q_velocity_m2ps3);
  q.read("q_yaw_rad2ps", noise.q_yaw_rad2ps);
  q.finish();
}

// --- multilateration, S eq. (38) ----------------------------------------------------------------

MultilaterationResult multilaterate(const std::vector<RangeObservation>& ranges,
                                    const RangeGeometry& geometry, double yaw_rad,
                                    const MultilaterationOptions& options) {
  MultilaterationResult result;
  const std::size_t n = ranges.size();
  if (n < 3) return result;
  // Horizontal "anchor" c_i = tag − rotated lever arm, and horizontal squared range ρ_i².
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  std::vector<Eigen::Vector2d> anchors(n);
  Eigen::VectorXd rho2(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& l = ranges[i].p_antenna_body;
    anchors[i] = ranges[i].p_tag_enu.head<2>() -
                 Eigen::Vector2d(c * l.x() - s * l.y(), s * l.x() + c * l.y());
    const double dz =
        geometry.horizontal ? 0.0 : geometry.vehicle_height_m + l.z() - ranges[i].p_tag_enu.z();
    rho2(static_cast<Eigen::Index>(i)) =
        std::max(0.0, ranges[i].range_m * ranges[i].range_m - dz * dz);
  }
  // ρ_i² = |p|² − 2 p·c_i + |c_i|²; subtracting the mean removes |p|²: a linear system in p.
  Eigen::Vector2d mean_anchor = Eigen::Vector2d::Zero();
  double mean_rho2 = 0.0;
  double mean_norm2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mean_anchor += anchors[i] / static_cast<double>(n);
    mean_rho2 += rho2(static_cast<Eigen::Index>(i)) / static_cast<double>(n);
    mean_norm2 += anchors[i].squaredNorm() / static_cast<double>(n);
  }
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd b(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    A.row(row) = -2.0 * (anchors[i] - mean_anchor).transpose();
    b(row) = rho2(row) - mean_rho2 - anchors[i].squaredNorm() + mean_norm2;
  }
  const Eigen::Matrix2d AtA = A.transpose() * A;
  // Collinear anchors (tags on one line) leave a mirror ambiguity: no fix.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(AtA);
  constexpr double kMinConditioning = 1e-6;  // smallest/largest eigenvalue of A^T A
  if (!(eigen.eigenvalues()(0) > kMinConditioning * eigen.eigenvalues()(1))) return result;
  Eigen::Vector2d p = AtA.ldlt().solve(A.transpose() * b);

  // Weighted Gauss–Newton on the (3-D) ranges.
  Eigen::MatrixXd J(n, 2);
  Eigen::VectorXd e(n);
  Eigen::VectorXd w(n);
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  for (int iteration = 0; iteration <= options.max_iterations; ++iteration) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto row = static_cast<Eigen::Index>(i);
      const RangePrediction prediction = predict_range(ranges[i], p.x(), p.y(), yaw_rad, geometry);
      J.row(row) = prediction.gradient.head<2>().transpose();
      e(row) = ranges[i].range_m - prediction.range_m;
      w(row) = 1.0 / (ranges[i].sigma_m * ranges[i].sigma_m);
    }
    normal = J.transpose() * w.asDiagonal() * J;
    result.iterations = iteration;
    if (iteration == options.max_iterations) break;
    const Eigen::LDLT<Eigen::Matrix2d> ldlt(normal);
    if (ldlt.info() != Eigen::Success) return result;
    const Eigen::Vector2d step = ldlt.solve(J.transpose() * w.asDiagonal() * e);
    if (!step.allFinite()) return result;
    p += step;
    if (step.norm() < options.tolerance_m) {
      // Refresh residuals and the normal matrix at the final point.
      for (std::size_t i = 0; i < n; ++i) {
        const auto row = static_cast<Eigen::Index>(i);
        const RangePrediction prediction =
            predict_range(ranges[i], p.x(), p.y(), yaw_rad, geometry);
        J.row(row) = prediction.gradient.head<2>().transpose();
        e(row) = ranges[i].range_m - prediction.range_m;
      }
      normal = J.transpose() * w.asDiagonal() * J;
      result.iterations = iteration + 1;
      break;
    }
  }
  const Eigen::LLT<Eigen::Matrix2d> llt(normal);
  if (llt.info() != Eigen::Success || !p.allFinite()) return result;
  // A point farther from every tag than the longest measured range (plus 3 sigma) cannot
  // explain the ranges: Gauss-Newton left the basin (outlier ranges, near-degenerate
  // geometry). Seen on the demo drive as an initial fix 1.5e8 m away. No fix, not a wild one.
  double longest_m = 0.0;
  double nearest_anchor_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    longest_m = std::max(longest_m, ranges[i].range_m + 3.0 * ranges[i].sigma_m);
    nearest_anchor_m = std::min(nearest_anchor_m, (p - anchors[i]).norm());
  }
  if (options.reject_wild_fixes && nearest_anchor_m > longest_m) return result;
  result.position = p;
  result.covariance = llt.solve(Eigen::Matrix2d::Identity());
  result.rms_residual_m = std::sqrt(e.squaredNorm() / static_cast<double>(n));
  result.ok = result.covariance.allFinite();
  return result;
}

// --- streaming driver ---------------------------------------------------------------------------

SongDriver::SongDriver(const EstimatorContext& context, const CommonOptions& common)
    : context_(context), common_(common) {
  common_.validate();
  if (context_.tags == nullptr) {
    throw Error("tags.csv", 0, "tag_id", "the Song methods need the tag database");
  }
  default_r1_ = common_.ranging.r1.value_or(kDefaultR1Dbm);
}

void SongDriver::require_range_conversion(bool only_for_start) const {
  const bool dbm = context_.meta == nullptr || context_.meta->rssi_unit == io::RssiUnit::kDbm;
  if (context_.ranging == nullptr && !common_.ranging.r1 && !dbm) {
    const auto& tags = context_.tags->tags();
    const bool every_tag_has_r1 =
        !tags.empty() && std::all_of(tags.begin(), tags.end(),
                                     [](const site::Tag& tag) { return tag.r1.has_value(); });
    // Without this the default -70 dBm at 1 m turns every 0-255 reading into a range out of
    // limits and the filter silently never initialises.
    if (!every_tag_has_r1) {
      throw Error(
          "dataset.yaml", 0, "rssi_unit",
          "RSSI is not in dBm, so the log-distance default (r1 = -70 dBm at 1 m) does "
          "not apply: give a ranging model (--ranging MODEL.txt, see tagnav calibrate) "
          "or ranging: {r1: ..., exponent: ...} in --config" +
              std::string(only_for_start ? "; or, since this method ranges only for its first "
                                           "fix, initial: {position: [x, y]} in --config"
                                         : ""));
    }
  }
}

std::optional<RangeObservation> SongDriver::convert(const io::RfidRecord& rfid) {
  const site::Tag* tag = context_.tags->find(rfid.tag_id);
  if (tag == nullptr) {
    reject("unknown_tag");
    return std::nullopt;
  }
  RangeObservation range;
  range.tag_id = rfid.tag_id;
  range.p_tag_enu = tag->position_enu;
  const bool have_antennas = context_.meta != nullptr && !context_.meta->antennas.empty();
  if (have_antennas) {
    if (rfid.antenna < 0 ||
        static_cast<std::size_t>(rfid.antenna) >= context_.meta->antennas.size()) {
      reject("unknown_antenna");
      return std::nullopt;
    }
    range.p_antenna_body = context_.meta->antennas[static_cast<std::size_t>(rfid.antenna)];
  } else if (rfid.antenna != 0) {  // S: one reader at the vehicle centre
    reject("unknown_antenna");
    return std::nullopt;
  }
  const RangingOptions& r = common_.ranging;
  double sigma = r.range_sigma_m;
  if (context_.ranging != nullptr) {
    range.range_m = context_.ranging->distance(rfid.rssi);
    if (r.sigma_from_model) sigma = context_.ranging->sigma_distance(rfid.rssi);
  } else {
    const double r1 = tag->r1.value_or(default_r1_);
    range.range_m = std::pow(10.0, (r1 - rfid.rssi) / (10.0 * r.exponent));
  }
  if (!std::isfinite(range.range_m) || range.range_m < r.min_range_m ||
      range.range_m > r.max_range_m) {
    reject("range out of limits");
    return std::nullopt;
  }
  range.sigma_m = positive_finite(sigma) ? sigma : r.range_sigma_m;
  return range;
}

const char* input_rejection(const io::Event& event, const std::optional<double>& last_t) {
  const double t = io::event_time(event);
  if (!std::isfinite(t)) return "non-finite time";
  if (last_t && t < *last_t) return "time going backwards";
  const bool finite = std::visit(
      [](const auto& record) {
        using T = std::decay_t<decltype(record)>;
        if constexpr (std::is_same_v<T, io::RfidRecord>) return std::isfinite(record.rssi);
        if constexpr (std::is_same_v<T, io::ImuRecord>)
          return record.accel.allFinite() && record.gyro.allFinite();
        if constexpr (std::is_same_v<T, io::WheelRecord>) return std::isfinite(record.speed);
        if constexpr (std::is_same_v<T, io::CompassRecord>) return std::isfinite(record.yaw);
        if constexpr (std::is_same_v<T, io::RangeRecord>)
          return std::isfinite(record.range_m) && std::isfinite(record.sigma_m);
        if constexpr (std::is_same_v<T, io::GnssRecord>)
          return record.position.allFinite() && std::isfinite(record.sigma_h_m) &&
                 std::isfinite(record.sigma_v_m) &&
                 (!record.speed_mps || std::isfinite(*record.speed_mps)) &&
                 (!record.course_rad || std::isfinite(*record.course_rad));
        if constexpr (std::is_same_v<T, io::OdometryRecord>)
          return std::isfinite(record.speed_mps) && std::isfinite(record.yaw_rate_rad_s);
      },
      event);
  if (!finite) return "non-finite value";
  if (const auto* wheel = std::get_if<io::WheelRecord>(&event);
      wheel && std::abs(wheel->speed) > kMaxWheelSpeedMps) {
    return "absurd wheel speed";
  }
  return nullptr;
}

void SongDriver::process(const io::Event& event, std::vector<Estimate>& out) {
  const double t = io::event_time(event);
  if (const char* reason = input_rejection(event, last_t_)) {
    reject(reason);
    return;
  }
  if (pending_ && t > pending_->t) flush_pending();
  if (!next_epoch_) next_epoch_ = static_cast<long long>(std::ceil(t * common_.output_rate_hz));
  emit_until(t, false, out);
  last_t_ = t;

  auto group_at = [&]() -> Group& {
    if (!pending_) pending_ = Group{t, {}, std::nullopt, std::nullopt};
    return *pending_;
  };
  if (const auto* imu = std::get_if<io::ImuRecord>(&event)) {
    on_imu(*imu);  // predicts to t with the previous input (zero-order hold)
    imu_ = *imu;
  } else if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    if (auto range = convert(*rfid)) {
      recent_.push_back({t, rfid->antenna, *range});
      if (recent_.size() > 64 && recent_.front().t < t - kRecentHorizonS) {
        recent_.erase(
            std::remove_if(recent_.begin(), recent_.end(),
                           [&](const RecentRange& r) { return r.t < t - kRecentHorizonS; }),
            recent_.end());
      }
      group_at().ranges.push_back(*range);
    }
  } else if (const auto* wheel = std::get_if<io::WheelRecord>(&event)) {
    Group& group = group_at();
    if (group.wheel_speed_mps) {
      reject("duplicate wheel reading");
    } else {
      group.wheel_speed_mps = wheel->speed;
      wheel_ = wheel->speed;
    }
  } else if (const auto* compass = std::get_if<io::CompassRecord>(&event)) {
    Group& group = group_at();
    if (group.compass_yaw_rad) {
      reject("duplicate compass reading");
    } else {
      group.compass_yaw_rad = math::wrap_angle(compass->yaw);
      compass_ = group.compass_yaw_rad;
    }
  } else {
    // ranges.csv, gnss.csv and odometry.csv (format version 2): not used by this driver yet.
    ignore("sensor not used by this method");
  }
}

void SongDriver::finish(std::vector<Estimate>& out) {
  if (pending_) flush_pending();
  if (last_t_) emit_until(*last_t_, true, out);
}

void SongDriver::flush_pending() {
  Group group = std::move(*pending_);
  pending_.reset();
  on_group(group);
}

void SongDriver::emit_until(double t, bool inclusive, std::vector<Estimate>& out) {
  if (!next_epoch_) return;
  const double rate = common_.output_rate_hz;
  const auto last =
      static_cast<long long>(inclusive ? std::floor(t * rate) : std::ceil(t * rate) - 1);
  if (last - *next_epoch_ > kMaxEpochsPerEvent) {
    const long long skipped = last - kMaxEpochsPerEvent - *next_epoch_;
    summary_.epochs_without_fix += static_cast<std::size_t>(skipped);
    *next_epoch_ += skipped;
  }
  for (; *next_epoch_ <= last; ++*next_epoch_) {
    const double te = static_cast<double>(*next_epoch_) / rate;
    if ((inclusive && te > t) || (!inclusive && te >= t)) break;  // guards rounding of t * rate
    std::optional<Estimate> estimate = estimate_at(te);
    const bool finite = estimate && estimate->position.allFinite() &&
                        estimate->velocity.allFinite() && std::isfinite(estimate->yaw) &&
                        estimate->covariance.allFinite();
    if (finite) {
      out.push_back(*estimate);
      ++summary_.epochs;
    } else {
      ++summary_.epochs_without_fix;
    }
  }
}

std::vector<RangeObservation> SongDriver::recent_ranges(double t, double window_s) const {
  std::vector<RangeObservation> ranges;
  std::vector<std::pair<io::TagId, int>> seen;
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it) {
    if (it->t > t) continue;
    if (it->t <= t - window_s) break;
    const std::pair<io::TagId, int> key{it->range.tag_id, it->antenna};
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
    seen.push_back(key);
    ranges.push_back(it->range);
  }
  return ranges;
}

std::optional<std::pair<State, StateMatrix>> SongDriver::initial_state(double t) const {
  const InitialState& init = common_.initial;
  State x = State::Zero();
  StateMatrix P = StateMatrix::Zero();
  const std::optional<double> yaw = init.yaw ? init.yaw : compass_;
  x(kYaw) = math::wrap_angle(yaw.value_or(0.0));
  // Unknown heading: a standard deviation of pi/sqrt(3) is that of a uniform angle.
  const double sigma_yaw = yaw ? init.sigma_yaw_rad : std::numbers::pi / std::sqrt(3.0);
  if (init.position) {
    x.head<2>() = *init.position;
    P(kPe, kPe) = P(kPn, kPn) = init.sigma_position_m * init.sigma_position_m;
    x.segment<2>(kVe) = init.velocity;
  } else {
    const MultilaterationResult fix =
        multilaterate(recent_ranges(t, init.init_window_s), common_.geometry, x(kYaw), {});
    if (!fix.ok) return std::nullopt;
    x.head<2>() = fix.position;
    P.block<2, 2>(kPe, kPe) = fix.covariance;
    if (wheel_) {
      x(kVe) = *wheel_ * std::cos(x(kYaw));
      x(kVn) = *wheel_ * std::sin(x(kYaw));
    } else {
      x.segment<2>(kVe) = init.velocity;
    }
  }
  P(kVe, kVe) = P(kVn, kVn) = init.sigma_velocity_mps * init.sigma_velocity_mps;
  P(kYaw, kYaw) = sigma_yaw * sigma_yaw;
  return std::make_pair(x, P);
}

MotionInput SongDriver::input_at(double t) const {
  if (!imu_ || t - imu_->t > common_.imu_timeout_s) return MotionInput::Zero();
  return MotionInput(imu_->accel.x(), imu_->accel.y(), imu_->gyro.z());
}

Estimate make_estimate(double t, const State& x, const StateMatrix& P, double vehicle_height_m,
                       int signals_used) {
  Estimate estimate;
  estimate.t = t;
  estimate.position = Eigen::Vector3d(x(kPe), x(kPn), vehicle_height_m);
  estimate.has_velocity = true;
  estimate.velocity = x.segment<2>(kVe);
  estimate.has_yaw = true;
  estimate.yaw = x(kYaw);
  estimate.has_covariance = true;
  estimate.covariance = P.block<2, 2>(kPe, kPe);
  estimate.signals_used = signals_used;
  return estimate;
}

}  // namespace tagnav::estimators::song
