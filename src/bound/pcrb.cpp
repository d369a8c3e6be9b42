#include "tagnav/bound/pcrb.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "summary.hpp"
#include "tagnav/bound/information_recursion.hpp"
#include "tagnav/bound/rssi_density.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/sim/simulate.hpp"
#include "vehicle_model.hpp"

namespace tagnav::bound {
namespace {

using detail::kAccelBias;
using detail::kCompassBias;
using detail::kCompassDisturbance;
using detail::kDim;
using detail::kGnssErrorEast;
using detail::kGnssErrorNorth;
using detail::kGyroBias;
using detail::kPe;
using detail::kPn;
using detail::kSpeed;
using detail::kWheelScale;
using detail::kYaw;
using detail::Matrix;
using detail::Vector;

// A noise-free wheel or compass reading would make the update singular: their variances
// never go below this (1 µm/s, 1 µrad), far below any real sensor.
constexpr double kMinSensorVariance = 1e-12;
constexpr double kSpeedOfLight = 299792458.0;  // [m/s]
constexpr double kMinDistanceM = 0.1;          // the channel's near-field clamp (sim/channel.cpp)
constexpr double kGnssWhiteShare = 0.01;       // a correlated fix's white part, share of its σ

[[noreturn]] void bad(const std::string& field, const std::string& message) {
  throw Error("", 0, field, message);
}

void require(bool ok, const char* field, const char* message) {
  if (!ok) bad(field, message);
}

enum class NodeKind : int {
  kReading = 0,
  kWheel = 1,
  kCompass = 2,
  kEpoch = 3,
  kGnssEast = 4,
  kGnssNorth = 5,
  kGnssSpeed = 6,
  kGnssCourse = 7
};

struct Node {
  double t = 0.0;
  NodeKind kind = NodeKind::kEpoch;
  std::size_t index = 0;  // into the record vector of its kind, or the epoch number
};

// The sensors the bound counts, with their noise (derived once from the inputs).
struct SensorModel {
  detail::MotionNoise motion;
  bool wheel = false;
  double wheel_variance = 0.0;
  bool compass = false;
  double compass_variance = 0.0;
  bool compass_disturbance = false;
  bool gnss = false;
  bool gnss_correlated = false;       // the fixes' errors are the Gauss–Markov states
  double gnss_speed_variance = 0.0;   // 0 = the fixes' speed is not counted
  double gnss_course_variance = 0.0;  // 0 = the fixes' course is not counted
  Matrix prior = Matrix::Zero();
};

SensorModel sensor_model(const io::Dataset& dataset, const ChannelInformation& info,
                         const BoundOptions& options) {
  SensorModel m;
  const auto& s = info.sensors;
  const bool imu = options.use_imu && s.imu.present && !dataset.imu.empty();
  m.prior(kPe, kPe) = m.prior(kPn, kPn) =
      options.start_position_sigma_m * options.start_position_sigma_m;
  m.prior(kSpeed, kSpeed) = options.start_speed_sigma_mps * options.start_speed_sigma_mps;
  m.prior(kYaw, kYaw) = options.start_yaw_sigma_rad * options.start_yaw_sigma_rad;
  if (imu) {
    // White noise σ per sample at rate f is the density σ^2 / f (same variance over 1/f).
    m.motion.speed_psd = s.imu.accel_noise_mps2 * s.imu.accel_noise_mps2 / s.imu.rate_hz;
    m.motion.yaw_psd = s.imu.gyro_noise_radps * s.imu.gyro_noise_radps / s.imu.rate_hz;
    m.motion.gyro_bias = true;
    m.motion.accel_bias = true;
    m.motion.gyro_bias_psd =
        s.imu.gyro_bias_walk_radps_per_sqrt_s * s.imu.gyro_bias_walk_radps_per_sqrt_s;
    m.motion.accel_bias_psd =
        s.imu.accel_bias_walk_mps2_per_sqrt_s * s.imu.accel_bias_walk_mps2_per_sqrt_s;
    m.prior(kGyroBias, kGyroBias) = s.imu.gyro_bias_radps * s.imu.gyro_bias_radps;
    m.prior(kAccelBias, kAccelBias) = s.imu.accel_bias_mps2 * s.imu.accel_bias_mps2;
  } else {
    m.motion.speed_psd =
        options.no_imu_accel_psd_mps2_per_sqrt_hz * options.no_imu_accel_psd_mps2_per_sqrt_hz;
    m.motion.yaw_psd = options.no_imu_yaw_rate_psd_radps_per_sqrt_hz *
                       options.no_imu_yaw_rate_psd_radps_per_sqrt_hz;
  }
  m.wheel = options.use_wheel && s.wheel.present && !dataset.wheel.empty();
  if (m.wheel) {
    m.wheel_variance = std::max(s.wheel.noise_mps * s.wheel.noise_mps, kMinSensorVariance);
    // The fixed scale-factor error is unknown to any estimator: it enters the prior with
    // the random per-run part (docs/bound.md).
    const double scale = std::hypot(s.wheel.scale_factor_error, s.wheel.scale_factor_sigma);
    m.prior(kWheelScale, kWheelScale) = scale * scale;
  }
  m.compass = options.use_compass && s.compass.present && !dataset.compass.empty();
  if (m.compass) {
    m.compass_variance = std::max(s.compass.noise_rad * s.compass.noise_rad, kMinSensorVariance);
    const double bias = std::hypot(s.compass.bias_rad, s.compass.bias_sigma_rad);
    m.prior(kCompassBias, kCompassBias) = bias * bias;
    if (s.compass.disturbance_sigma_rad > 0.0) {
      m.compass_disturbance = true;
      m.motion.disturbance_sigma_rad = s.compass.disturbance_sigma_rad;
      m.motion.disturbance_length_m = s.compass.disturbance_decorrelation_m;
      m.prior(kCompassDisturbance, kCompassDisturbance) =
          s.compass.disturbance_sigma_rad * s.compass.disturbance_sigma_rad;
    }
  }
  m.gnss = options.use_gnss && !dataset.gnss.empty();
  if (m.gnss && s.gnss.correlation_time_s > 0.0 && s.gnss.noise_h_m > 0.0) {
    // Correlated receiver errors (the simulator's first-order Gauss–Markov, sim/gnss.cpp):
    // two error states, so that successive fixes count only what is new in them.
    m.gnss_correlated = true;
    m.motion.gnss_error_sigma_m = s.gnss.noise_h_m;
    m.motion.gnss_correlation_time_s = s.gnss.correlation_time_s;
    m.prior(kGnssErrorEast, kGnssErrorEast) = m.prior(kGnssErrorNorth, kGnssErrorNorth) =
        s.gnss.noise_h_m * s.gnss.noise_h_m;
  }
  if (m.gnss && s.gnss.velocity) {
    // gnss.csv states no σ for speed and course: the sensor model's white noise, when it has
    // one (a noise-free figure would claim infinite information).
    if (s.gnss.speed_noise_mps > 0.0)
      m.gnss_speed_variance = s.gnss.speed_noise_mps * s.gnss.speed_noise_mps;
    if (s.gnss.course_noise_rad > 0.0)
      m.gnss_course_variance = s.gnss.course_noise_rad * s.gnss.course_noise_rad;
  }
  return m;
}

// Gradient of the mean RSSI [dB] of one reading with respect to the state.
class ReadingGeometry {
 public:
  ReadingGeometry(const sim::ChannelOptions& channel, const std::optional<geo::Road>& road,
                  double image_baseline_m)
      : channel_(channel),
        road_(road),
        half_baseline_m_(0.5 * (image_baseline_m > 0.0
                                    ? image_baseline_m
                                    : kSpeedOfLight / channel.image.frequency_hz)) {}

  Vector gradient(const detail::TruthSample& truth, const Eigen::Vector3d& lever,
                  const Eigen::Vector3d& p_tag_enu, double r1_dbm) const {
    const double c = std::cos(truth.yaw), s = std::sin(truth.yaw);
    // Antenna position p + R(ψ) lever (zero roll; the pitch of a road gradient is neglected
    // in the horizontal lever arm) and its derivative with respect to ψ.
    const Eigen::Vector3d rotated(c * lever.x() - s * lever.y(), s * lever.x() + c * lever.y(),
                                  lever.z());
    const Eigen::Vector2d d_rotated_d_yaw(-s * lever.x() - c * lever.y(),
                                          c * lever.x() - s * lever.y());
    const Eigen::Vector3d p_antenna = truth.position + rotated;
    Eigen::Vector2d grad = Eigen::Vector2d::Zero();  // dμ / d(antenna east, north)
    if (channel_.propagation == sim::PropagationModel::kLogDistance || !road_) {
      const Eigen::Vector3d delta = p_antenna - p_tag_enu;
      const double d = delta.norm();
      if (d > kMinDistanceM) {
        // μ = r1 - 10 n log10 d (T eq. (1) with exponent n): dμ/da = -10 n / ln 10 (a - tag) / d^2.
        grad = -10.0 * channel_.path_loss_exponent / std::numbers::ln10 * delta.head<2>() / (d * d);
      }
    } else {
      auto mean_at = [&](const Eigen::Vector3d& a) {
        const geo::RoadCoordinates ra = road_->project(a);
        const geo::RoadCoordinates rt = road_->project(p_tag_enu);
        return sim::mean_received_power_dbm(channel_, r1_dbm, (a - p_tag_enu).norm(),
                                            {rt.station_m, rt.offset_m, rt.height_m},
                                            {ra.station_m, ra.offset_m, lever.z()});
      };
      for (int axis = 0; axis < 2; ++axis) {
        Eigen::Vector3d step = Eigen::Vector3d::Zero();
        step(axis) = half_baseline_m_;
        grad(axis) =
            (mean_at(p_antenna + step) - mean_at(p_antenna - step)) / (2.0 * half_baseline_m_);
      }
    }
    Vector h = Vector::Zero();
    h(kPe) = grad.x();
    h(kPn) = grad.y();
    h(kYaw) = grad.dot(d_rotated_d_yaw);
    return h;
  }

 private:
  const sim::ChannelOptions& channel_;
  const std::optional<geo::Road>& road_;
  double half_baseline_m_;
};

double rms(const std::vector<double>& squares) {
  if (squares.empty()) return 0.0;
  double sum = 0.0;
  for (double v : squares) sum += v;
  return std::sqrt(sum / static_cast<double>(squares.size()));
}

}  // namespace

void BoundOptions::validate() const {
  require(epoch_interval_s >= 0.001 && epoch_interval_s <= 60.0, "epoch_interval_s",
          "expected an interval in [0.001, 60] s");
  require(max_step_s > 0.0 && max_step_s <= 1.0, "max_step_s", "expected a step in (0, 1] s");
  require(batch_s >= 0.0 && batch_s <= max_step_s, "batch_s",
          "expected a batch in [0, max_step_s] s (0 = no batching)");
  require(start_position_sigma_m > 0.0 && std::isfinite(start_position_sigma_m),
          "start_position_sigma_m", "expected a positive σ in metres");
  require(start_speed_sigma_mps > 0.0 && std::isfinite(start_speed_sigma_mps),
          "start_speed_sigma_mps", "expected a positive σ in m/s");
  require(start_yaw_sigma_rad > 0.0 && std::isfinite(start_yaw_sigma_rad), "start_yaw_sigma_rad",
          "expected a positive σ in rad");
  require(
      no_imu_accel_psd_mps2_per_sqrt_hz > 0.0 && std::isfinite(no_imu_accel_psd_mps2_per_sqrt_hz),
      "no_imu_accel_psd_mps2_per_sqrt_hz", "expected a positive density");
  require(no_imu_yaw_rate_psd_radps_per_sqrt_hz > 0.0 &&
              std::isfinite(no_imu_yaw_rate_psd_radps_per_sqrt_hz),
          "no_imu_yaw_rate_psd_radps_per_sqrt_hz", "expected a positive density");
  require(image_gradient_baseline_m >= 0.0 && image_gradient_baseline_m <= 10.0,
          "image_gradient_baseline_m", "expected a baseline in [0, 10] m (0 = one wavelength)");
  require(std::isfinite(summary_start_s) && std::isfinite(summary_end_s), "summary_start_s",
          "expected finite summary window bounds");
}

std::optional<EpochBound> BoundResult::at(double t) const {
  if (epochs.empty() || !(t >= epochs.front().t) || !(t <= epochs.back().t)) return std::nullopt;
  const auto it = std::lower_bound(epochs.begin(), epochs.end(), t,
                                   [](const EpochBound& e, double value) { return e.t < value; });
  if (it->t == t || it == epochs.begin()) return *it;
  const EpochBound& b = *it;
  const EpochBound& a = *(it - 1);
  const double w = (t - a.t) / (b.t - a.t);
  auto mix = [w](double x, double y) { return (1.0 - w) * x + w * y; };
  EpochBound e;
  e.t = t;
  e.along_m = mix(a.along_m, b.along_m);
  e.cross_m = mix(a.cross_m, b.cross_m);
  e.horizontal_m = mix(a.horizontal_m, b.horizontal_m);
  e.smooth_along_m = mix(a.smooth_along_m, b.smooth_along_m);
  e.smooth_cross_m = mix(a.smooth_cross_m, b.smooth_cross_m);
  e.smooth_horizontal_m = mix(a.smooth_horizontal_m, b.smooth_horizontal_m);
  e.speed_mps = mix(a.speed_mps, b.speed_mps);
  e.yaw_rad = mix(a.yaw_rad, b.yaw_rad);
  e.readings = b.readings;
  return e;
}

namespace detail {
void summarise(BoundResult& result, double start_s, double end_s) {
  std::array<std::vector<double>, 6> squares;
  for (const auto& e : result.epochs) {
    if (end_s >= start_s && (e.t < start_s || e.t > end_s)) continue;
    squares[0].push_back(e.along_m * e.along_m);
    squares[1].push_back(e.cross_m * e.cross_m);
    squares[2].push_back(e.horizontal_m * e.horizontal_m);
    squares[3].push_back(e.smooth_along_m * e.smooth_along_m);
    squares[4].push_back(e.smooth_cross_m * e.smooth_cross_m);
    squares[5].push_back(e.smooth_horizontal_m * e.smooth_horizontal_m);
  }
  result.rms_along_m = rms(squares[0]);
  result.rms_cross_m = rms(squares[1]);
  result.rms_horizontal_m = rms(squares[2]);
  result.smooth_rms_along_m = rms(squares[3]);
  result.smooth_rms_cross_m = rms(squares[4]);
  result.smooth_rms_horizontal_m = rms(squares[5]);
}
}  // namespace detail

BoundResult compute_bound(const io::Dataset& dataset, const ChannelInformation& information,
                          const BoundOptions& options, const ProgressCallback& progress) {
  return detail::compute_weighted_bound(dataset, nullptr, information, options, progress);
}

namespace detail {

BoundResult compute_weighted_bound(const io::Dataset& dataset,
                                   const std::vector<double>* reading_weights,
                                   const ChannelInformation& information,
                                   const BoundOptions& options, const ProgressCallback& progress) {
  TAGNAV_CHECK(reading_weights == nullptr || reading_weights->size() == dataset.rfid.size(),
               "one weight per reading");
  options.validate();
  information.channel.validate();
  information.sensors.validate();
  if (dataset.groundtruth.size() < 2) {
    throw Error("groundtruth.csv", 0, "groundtruth",
                "the bound is evaluated along the true trajectory: groundtruth.csv with at least "
                "2 rows is required");
  }
  const std::vector<Eigen::Vector3d>& antennas =
      information.antennas.empty() ? dataset.meta.antennas : information.antennas;
  if (options.use_rfid && antennas.empty()) {
    throw Error("dataset.yaml", 0, "vehicle.antennas", "the bound needs the antenna lever arms");
  }
  const detail::TruthTrack truth(dataset.groundtruth);
  const double t0 = truth.start();
  const double t1 = truth.end();
  const SensorModel sensors = sensor_model(dataset, information, options);

  std::optional<geo::Road> road;
  if (information.road) {
    road.emplace(*information.road);
  } else if (dataset.meta.road) {
    road.emplace(*dataset.meta.road);
  }
  const RssiNoiseDensity density(information.channel, information.r1_known);
  BoundResult result;
  result.reading = density.information();
  result.source = information.source;
  const double reading_variance = 1.0 / result.reading.fisher_per_db2;
  const ReadingGeometry geometry(information.channel, road, options.image_gradient_baseline_m);

  // The measurements, each with its own time.
  std::vector<Node> nodes;
  struct Reading {
    Eigen::Vector3d lever;
    Eigen::Vector3d p_tag_enu;
    double r1_dbm;
    double weight;  // expected number of such readings (1 for a decoded one)
  };
  // Expected readings below this weight carry no measurable information.
  constexpr double kMinReadingWeight = 1e-6;
  std::vector<Reading> readings;
  if (options.use_rfid) {
    readings.reserve(dataset.rfid.size());
    for (std::size_t i = 0; i < dataset.rfid.size(); ++i) {
      const auto& r = dataset.rfid[i];
      const double weight = reading_weights != nullptr ? (*reading_weights)[i] : 1.0;
      if (weight < kMinReadingWeight) continue;
      const site::Tag* tag = dataset.tags.find(r.tag_id);
      if (tag == nullptr || r.antenna < 0 ||
          static_cast<std::size_t>(r.antenna) >= antennas.size() || r.t < t0 || r.t > t1) {
        ++result.readings_skipped;
        continue;
      }
      nodes.push_back({r.t, NodeKind::kReading, readings.size()});
      readings.push_back({antennas[static_cast<std::size_t>(r.antenna)], tag->position_enu,
                          tag->r1.value_or(information.channel.r1_dbm), weight});
    }
    result.readings_used = readings.size();
  }
  if (sensors.wheel) {
    for (std::size_t i = 0; i < dataset.wheel.size(); ++i) {
      const double t = dataset.wheel[i].t;
      if (t >= t0 && t <= t1) nodes.push_back({t, NodeKind::kWheel, i});
    }
  }
  if (sensors.compass) {
    for (std::size_t i = 0; i < dataset.compass.size(); ++i) {
      const double t = dataset.compass[i].t;
      if (t >= t0 && t <= t1) nodes.push_back({t, NodeKind::kCompass, i});
    }
  }
  if (sensors.gnss) {
    for (std::size_t i = 0; i < dataset.gnss.size(); ++i) {
      const io::GnssRecord& fix = dataset.gnss[i];
      if (!(fix.t >= t0 && fix.t <= t1) || !(fix.sigma_h_m > 0.0)) continue;
      nodes.push_back({fix.t, NodeKind::kGnssEast, i});
      nodes.push_back({fix.t, NodeKind::kGnssNorth, i});
      if (fix.speed_mps && sensors.gnss_speed_variance > 0.0) {
        nodes.push_back({fix.t, NodeKind::kGnssSpeed, i});
      }
      if (fix.course_rad && sensors.gnss_course_variance > 0.0) {
        nodes.push_back({fix.t, NodeKind::kGnssCourse, i});
      }
      ++result.gnss_fixes_used;
    }
  }
  std::stable_sort(nodes.begin(), nodes.end(),
                   [](const Node& a, const Node& b) { return a.t < b.t; });

  // The grid of the recursion: the epochs and, with batching, boundaries every batch_s (else
  // every measurement time). A measurement joins the first grid time at or after it, so the
  // filtering bound at an epoch includes every measurement up to the epoch.
  const auto n_epochs =
      static_cast<std::size_t>(std::floor((t1 - t0) / options.epoch_interval_s + 1e-9)) + 1;
  std::vector<double> grid;
  for (std::size_t k = 0; k < n_epochs; ++k) {
    grid.push_back(t0 + static_cast<double>(k) * options.epoch_interval_s);
  }
  if (options.batch_s > 0.0) {
    const auto n_batches = static_cast<std::size_t>(std::ceil((t1 - t0) / options.batch_s));
    for (std::size_t k = 1; k <= n_batches; ++k) {
      grid.push_back(std::min(t1, t0 + static_cast<double>(k) * options.batch_s));
    }
  } else {
    for (const Node& node : nodes) grid.push_back(node.t);
  }
  grid.push_back(t1);
  std::sort(grid.begin(), grid.end());
  constexpr double kSameTimeS = 1e-9;  // grid times closer than this are one (round-off)
  grid.erase(
      std::unique(grid.begin(), grid.end(), [](double a, double b) { return b - a < kSameTimeS; }),
      grid.end());
  auto grid_index = [&](double t) {
    return static_cast<std::size_t>(std::lower_bound(grid.begin(), grid.end(), t - kSameTimeS) -
                                    grid.begin());
  };
  std::vector<std::ptrdiff_t> epoch_at(grid.size(), -1);
  for (std::size_t k = 0; k < n_epochs; ++k) {
    epoch_at[grid_index(t0 + static_cast<double>(k) * options.epoch_interval_s)] =
        static_cast<std::ptrdiff_t>(k);
  }
  // first[i] .. first[i + 1]: the nodes applied at grid time i.
  std::vector<std::size_t> first(grid.size() + 1, 0);
  {
    std::size_t j = 0;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      first[i] = j;
      while (j < nodes.size() && nodes[j].t <= grid[i] + kSameTimeS) ++j;
    }
    first[grid.size()] = j;
    TAGNAV_CHECK(j == nodes.size(), "measurements beyond the grid");
  }

  // Information row of a measurement, mapped to the state at its grid time t_g >= t: the
  // deterministic motion over the short gap gives x(t) = Φ(t, t_g) x(t_g) with
  // Φ ≈ I - A (t_g - t) to first order (the process noise over <= batch_s is neglected:
  // docs/bound.md). A_grid: the motion Jacobian at the grid time.
  auto measurement = [&](const Node& node, double t_grid, const Matrix& A_grid,
                         double& variance) -> Vector {
    Vector h = Vector::Zero();
    switch (node.kind) {
      case NodeKind::kReading: {
        const Reading& r = readings[node.index];
        variance = reading_variance / r.weight;  // w readings carry w times the information
        h = geometry.gradient(truth.at(node.t), r.lever, r.p_tag_enu, r.r1_dbm);
        break;
      }
      case NodeKind::kWheel:
        // z = v (1 + s) + n, linearised at s = 0.
        h(kSpeed) = 1.0;
        h(kWheelScale) = truth.at(node.t).speed;
        variance = sensors.wheel_variance;
        break;
      case NodeKind::kCompass:
        h(kYaw) = 1.0;
        h(kCompassBias) = 1.0;
        if (sensors.compass_disturbance) h(kCompassDisturbance) = 1.0;
        variance = sensors.compass_variance;
        break;
      case NodeKind::kGnssEast:
      case NodeKind::kGnssNorth: {
        // A fix of the vehicle centre. Its error is the Gauss–Markov state of its axis when
        // the receiver's is correlated (z = p + e + v: the simulator's error is all e; a white
        // v of kGnssWhiteShare × σ keeps the backward information finite — Y ~ 1/var(v) —
        // and changes the bound by far less than its printed digits), else white with the
        // fix's own σ per axis (docs/bound.md "GNSS").
        const bool east = node.kind == NodeKind::kGnssEast;
        h(east ? kPe : kPn) = 1.0;
        if (sensors.gnss_correlated) {
          h(east ? kGnssErrorEast : kGnssErrorNorth) = 1.0;
          const double white = kGnssWhiteShare * sensors.motion.gnss_error_sigma_m;
          variance = white * white;
        } else {
          const double sigma = dataset.gnss[node.index].sigma_h_m;
          variance = std::max(sigma * sigma, kMinSensorVariance);
        }
        break;
      }
      case NodeKind::kGnssSpeed:
        h(kSpeed) = 1.0;
        variance = sensors.gnss_speed_variance;
        break;
      case NodeKind::kGnssCourse:
        h(kYaw) = 1.0;  // the course over ground is the heading of a car that does not slip
        variance = sensors.gnss_course_variance;
        break;
      case NodeKind::kEpoch:
        variance = 0.0;
        break;
    }
    const double gap = t_grid - node.t;
    if (gap > kSameTimeS) h = (h - gap * (A_grid.transpose() * h)).eval();
    return h;
  };

  // Steps between two grid times (<= max_step_s each), linearised at mid-step.
  constexpr std::size_t kMaxSubsteps = 4096;
  auto for_each_step = [&](double ta, double tb, bool reverse, auto&& apply) {
    const double span = tb - ta;
    if (!(span > 0.0)) return;
    const auto n =
        std::min(kMaxSubsteps, static_cast<std::size_t>(std::ceil(span / options.max_step_s)));
    const double dt = span / static_cast<double>(n);
    Matrix F, Q;
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t step = reverse ? n - 1 - j : j;
      detail::transition(truth.at(ta + (static_cast<double>(step) + 0.5) * dt), sensors.motion, dt,
                         F, Q);
      apply(F, Q);
    }
  };

  // Forward pass: the filtering bound at every epoch.
  ForwardRecursion<kDim> forward(sensors.prior);
  std::vector<Matrix> filtered(n_epochs, Matrix::Zero());
  std::vector<std::size_t> counts(n_epochs, 0);
  std::size_t since_epoch = 0;
  const std::size_t report_every = std::max<std::size_t>(1, grid.size() / 100);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (i > 0) {
      for_each_step(grid[i - 1], grid[i], false,
                    [&](const Matrix& F, const Matrix& Q) { forward.predict(F, Q); });
    }
    const Matrix A_grid = first[i + 1] > first[i]
                              ? detail::continuous_jacobian(truth.at(grid[i]), sensors.motion)
                              : Matrix::Zero();
    for (std::size_t j = first[i]; j < first[i + 1]; ++j) {
      double variance = 0.0;
      const Vector h = measurement(nodes[j], grid[i], A_grid, variance);
      forward.update(h, variance);
      if (nodes[j].kind == NodeKind::kReading) ++since_epoch;
    }
    if (epoch_at[i] >= 0) {
      const auto k = static_cast<std::size_t>(epoch_at[i]);
      filtered[k] = forward.covariance();
      counts[k] = since_epoch;
      since_epoch = 0;
    }
    if (progress && i % report_every == 0) {
      progress("forward", static_cast<double>(i) / static_cast<double>(grid.size()));
    }
  }

  // Backward pass: the information of the later measurements, combined at each epoch.
  BackwardInformation<kDim> backward;
  std::vector<Matrix> smoothed(n_epochs, Matrix::Zero());
  for (std::size_t i = grid.size(); i-- > 0;) {
    if (epoch_at[i] >= 0) {
      const auto k = static_cast<std::size_t>(epoch_at[i]);
      smoothed[k] = backward.smoothed(filtered[k]);
    }
    const Matrix A_grid = first[i + 1] > first[i]
                              ? detail::continuous_jacobian(truth.at(grid[i]), sensors.motion)
                              : Matrix::Zero();
    for (std::size_t j = first[i]; j < first[i + 1]; ++j) {
      double variance = 0.0;
      const Vector h = measurement(nodes[j], grid[i], A_grid, variance);
      backward.update(h, variance);
    }
    if (i > 0) {
      for_each_step(grid[i - 1], grid[i], true,
                    [&](const Matrix& F, const Matrix& Q) { backward.retrodict(F, Q); });
    }
    if (progress && i % report_every == 0) {
      progress("backward", 1.0 - static_cast<double>(i) / static_cast<double>(grid.size()));
    }
  }

  // Along / cross-track: the road's heading at the true position, else the true heading.
  result.epochs.reserve(n_epochs);
  for (std::size_t k = 0; k < n_epochs; ++k) {
    const double t = t0 + static_cast<double>(k) * options.epoch_interval_s;
    const detail::TruthSample x = truth.at(t);
    const double heading = road ? road->heading_at(road->project(x.position).station_m) : x.yaw;
    const Eigen::Vector2d along(std::cos(heading), std::sin(heading));
    const Eigen::Vector2d cross(-along.y(), along.x());
    auto sigma = [](const Matrix& P, const Eigen::Vector2d& u) {
      return std::sqrt(std::max(0.0, u.dot(P.block<2, 2>(kPe, kPe) * u)));
    };
    const Matrix& P = filtered[k];
    const Matrix& S = smoothed[k];
    EpochBound e;
    e.t = t;
    e.along_m = sigma(P, along);
    e.cross_m = sigma(P, cross);
    e.horizontal_m = std::sqrt(std::max(0.0, P(kPe, kPe) + P(kPn, kPn)));
    e.smooth_along_m = sigma(S, along);
    e.smooth_cross_m = sigma(S, cross);
    e.smooth_horizontal_m = std::sqrt(std::max(0.0, S(kPe, kPe) + S(kPn, kPn)));
    e.speed_mps = std::sqrt(std::max(0.0, P(kSpeed, kSpeed)));
    e.yaw_rad = std::sqrt(std::max(0.0, P(kYaw, kYaw)));
    e.readings = counts[k];
    TAGNAV_CHECK(std::isfinite(e.horizontal_m) && std::isfinite(e.smooth_horizontal_m),
                 "bound not finite");
    result.epochs.push_back(e);
  }
  detail::summarise(result, options.summary_start_s, options.summary_end_s);
  return result;
}

}  // namespace detail

BoundResult compute_scenario_bound(const sim::Scenario& scenario, std::uint64_t seed,
                                   const BoundOptions& options, const ProgressCallback& progress) {
  sim::ProgressCallback simulate_progress;
  if (progress) {
    simulate_progress = [&](std::string_view, double fraction) { progress("simulate", fraction); };
  }
  const io::Dataset dataset = sim::simulate(scenario, seed, simulate_progress);
  return compute_bound(dataset, channel_information(scenario), options, progress);
}

}  // namespace tagnav::bound
