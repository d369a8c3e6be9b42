#include "tagnav/estimators/fukf.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/filter/federated.hpp"

namespace tagnav::estimators {
namespace {

// Local filter 1's range update with the statistics of the shared scale (shared_scale_ranges,
// not in S): the sigma points of beta1 P1 (the shared estimate's spread, not S eq. 34's
// P1 = P / beta1) give the statistically linearised model z ~ zbar + H (x - xbar) with its
// linearisation error E = P_ZZ - H P H^T; the linear update of P1 with it (R + E) adds to the
// fusion exactly the information a centralised UKF's update would (S eq. 36: the betas cancel).
filter::UpdateResult shared_scale_update(FukfEstimator::LocalFilter& local,
                                         const song::FusionMeasurement& rows, double beta,
                                         const filter::MerweParameters& parameters) {
  constexpr int n = song::kStateDim;
  filter::UpdateResult result;
  const song::State x = local.state();
  const song::StateMatrix P1 = local.covariance();
  const song::StateMatrix P = beta * P1;
  const filter::MerweSigmaPoints<n> sigma(parameters);
  filter::MerweSigmaPoints<n>::Points X;
  if (!sigma.generate(x, P, X)) {
    result.status = filter::UpdateStatus::kCholeskyFailed;
    return result;
  }
  const Eigen::Index m = rows.size();
  Eigen::MatrixXd Z(m, X.cols());
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const song::State point = X.col(i);
    rows.predict_into(point, Z.col(i));
  }
  const Eigen::VectorXd zbar = Z * sigma.mean_weights();
  Eigen::MatrixXd Pzz = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd Pxz = Eigen::MatrixXd::Zero(n, m);
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const double w = sigma.covariance_weights()(i);
    const Eigen::VectorXd dz = Z.col(i) - zbar;
    Pzz.noalias() += w * dz * dz.transpose();
    Pxz.noalias() += w * (X.col(i) - x) * dz.transpose();
  }
  const Eigen::MatrixXd H = P.ldlt().solve(Pxz).transpose();  // H = Pxz^T P^-1
  Eigen::MatrixXd R(m, m);
  rows.noise_into(R);
  const Eigen::MatrixXd E = Pzz - H * P * H.transpose();
  const Eigen::MatrixXd S = H * P1 * H.transpose() + R + E;
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) {
    result.status = filter::UpdateStatus::kInnovationNotPositiveDefinite;
    return result;
  }
  Eigen::VectorXd z(m);
  rows.measured_into(z);
  const Eigen::MatrixXd K = llt.solve(H * P1).transpose();  // P1 H^T S^-1
  const Eigen::VectorXd y = z - zbar;
  if (!y.allFinite() || !K.allFinite()) {
    result.status = filter::UpdateStatus::kNotFinite;
    return result;
  }
  local.reset(x + K * y, P1 - K * S * K.transpose());
  result.status = filter::UpdateStatus::kOk;
  result.diagnostics = filter::UpdateDiagnostics{y, S};
  return result;
}

// How far the ranges local filter 1 reads are from its estimate: max |z - h(x)| / sigma(d)
// over the update's ranges, h at the local filter's mean (the divergence switch's measure).
// Also the signed drift of the CUSUM (divergence_cusum_*): the sum of the residuals
// (h(x) - z) / sigma(d), each clamped to +-kDriftClampSigmas so that one outlier reading
// (+20 dB: a range far too short) adds at most that much, over sqrt(n).
constexpr double kDriftClampSigmas = 3.0;

struct RangeDisagreement {
  double max_sigmas = 0.0;     ///< max |z - h(x)| / sigma(d)
  double signed_sigmas = 0.0;  ///< sum clamp((h(x) - z) / sigma(d)) / sqrt(n)
};

template <class Rows>
RangeDisagreement range_disagreement_into(const song::State& x, const song::FusionMeasurement& rows,
                                          Rows& predicted, Rows& measured) {
  rows.predict_into(x, predicted);
  rows.measured_into(measured);
  RangeDisagreement d;
  for (std::size_t i = 0; i < rows.ranges.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);  // the ranges are the first rows (S eq. 17)
    const double sigmas = (predicted(row) - measured(row)) / rows.ranges[i].sigma_m;
    d.max_sigmas = std::max(d.max_sigmas, std::abs(sigmas));
    d.signed_sigmas += std::clamp(sigmas, -kDriftClampSigmas, kDriftClampSigmas);
  }
  d.signed_sigmas /= std::sqrt(static_cast<double>(rows.ranges.size()));
  return d;
}

RangeDisagreement range_disagreement(const song::State& x, const song::FusionMeasurement& rows) {
  const Eigen::Index m = rows.size();
  if (m > filter::kMaxStackRows) {
    Eigen::VectorXd predicted(m), measured(m);
    return range_disagreement_into(x, rows, predicted, measured);
  }
  // On the stack, as song::update_with_measured: no allocation per range update.
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, filter::kMaxStackRows, 1> predicted(m), measured(m);
  return range_disagreement_into(x, rows, predicted, measured);
}

}  // namespace

void FukfOptions::validate() const {
  common.validate();
  process_noise.validate();
  standstill.validate();
  sigma_points.validate(song::kStateDim);
  song::validate_sensor_noise(wheel_sigma_mps, compass_sigma_rad, nonholonomic_sigma_mps);
  for (const auto& [field, betas] :
       {std::pair{"beta_few_tags", beta_few_tags}, std::pair{"beta_many_tags", beta_many_tags}}) {
    const std::array<double, 2> values = {betas(0), betas(1)};
    if (!filter::InformationSharing::valid(values)) {
      throw Error("", 0, field,
                  "expected [beta1, beta2], each in (0, 1], summing to 1 (S eq. 35, beta_m = 0)");
    }
  }
  if (tag_threshold < 0) throw Error("", 0, "tag_threshold", "expected >= 0");
  if (!(beta_window_s > 0.0) || !std::isfinite(beta_window_s)) {
    throw Error("", 0, "beta_window_s", "expected > 0 [s]");
  }
  if (!(divergence_sigmas >= 0.0) || !std::isfinite(divergence_sigmas)) {
    throw Error("", 0, "divergence_sigmas", "expected >= 0 [sigma] (0 = S's update always)");
  }
  if (divergence_sigmas > 0.0 &&
      !(recovered_sigmas >= 0.0 && recovered_sigmas < divergence_sigmas)) {
    throw Error("", 0, "recovered_sigmas", "expected >= 0 and < divergence_sigmas [sigma]");
  }
  if (!(divergence_window_s > 0.0) || !std::isfinite(divergence_window_s)) {
    throw Error("", 0, "divergence_window_s", "expected > 0 [s]");
  }
  if (divergence_min_updates < 1) throw Error("", 0, "divergence_min_updates", "expected >= 1");
  if (!(divergence_cusum_drift > 0.0) || !std::isfinite(divergence_cusum_drift)) {
    throw Error("", 0, "divergence_cusum_drift", "expected > 0 [sigma per update]");
  }
  if (!(divergence_cusum_limit >= 0.0) || !std::isfinite(divergence_cusum_limit)) {
    throw Error("", 0, "divergence_cusum_limit", "expected >= 0 [sigma] (0 = off)");
  }
}

FukfOptions FukfOptions::from_yaml(const YAML::Node& node) {
  FukfOptions options;
  song::OptionReader reader(node, "");
  reader.read_filter(options);
  reader.read("beta_few_tags", options.beta_few_tags);
  reader.read("beta_many_tags", options.beta_many_tags);
  reader.read("tag_threshold", options.tag_threshold);
  reader.read("beta_window_s", options.beta_window_s);
  reader.read("shared_scale_ranges", options.shared_scale_ranges);
  reader.read("divergence_sigmas", options.divergence_sigmas);
  reader.read("recovered_sigmas", options.recovered_sigmas);
  reader.read("divergence_window_s", options.divergence_window_s);
  reader.read("divergence_min_updates", options.divergence_min_updates);
  reader.read("divergence_cusum_drift", options.divergence_cusum_drift);
  reader.read("divergence_cusum_limit", options.divergence_cusum_limit);
  reader.read_sigma_points(options.sigma_points.alpha, options.sigma_points.beta,
                           options.sigma_points.kappa);
  reader.finish();
  options.validate();
  return options;
}

FukfEstimator::FukfEstimator(const EstimatorContext& context, const FukfOptions& options)
    : FilterDriver(context, (options.validate(), options.common),
                   song::FilterDriver::sensors_of(options)),
      options_(options) {
  betas_ = options_.beta_few_tags;
}

void FukfEstimator::share(const song::State& x, const song::StateMatrix& P,
                          const Eigen::Vector2d& betas) {
  for (int j = 0; j < 2; ++j) {
    auto& local = (*locals_)[static_cast<std::size_t>(j)];
    local.reset(x, filter::InformationSharing::local_covariance<song::kStateDim>(
                       P, betas(j)));  // S eq. (34)
    local.set_process_noise_scale(filter::InformationSharing::process_noise_scale(betas(j)));
  }
  betas_ = betas;
}

void FukfEstimator::predict_to(double t) {
  // Zero-order hold: the input valid at the start of the interval, until it expires.
  predict_held(t_filter_, t, [&](const song::MotionInput& u, double dt) {
    for (int j = 0; j < 2; ++j) {
      auto& local = (*locals_)[static_cast<std::size_t>(j)];
      if (!local.predict(u, dt).ok()) {
        // No Cholesky factor: restart this local filter's covariance from the initial one.
        local.reset(local.state(), P0_ / betas_(j));
        local.predict(u, dt);
      }
    }
  });
  t_filter_ = std::max(t_filter_, t);
}

bool FukfEstimator::initialise(double t) {
  const auto init = initial_state(t);
  if (!init) return false;
  filter::UkfOptions ukf_options;
  ukf_options.sigma = options_.sigma_points;
  ukf_options.gate_probability = options_.common.gate_probability;
  song::MotionModel model;
  model.noise_options = options_.process_noise;
  P0_ = init->second;
  locals_.emplace(std::array<LocalFilter, 2>{LocalFilter(model, init->first, P0_, ukf_options),
                                             LocalFilter(model, init->first, P0_, ukf_options)});
  share(init->first, P0_, options_.beta_few_tags);
  t_filter_ = t;
  return true;
}

void FukfEstimator::update_vehicle(const song::FusionMeasurement& wheel) {
  // The odometry speed is a wheel measurement of local filter 2 (S eq. 20); its yaw rate
  // drives both local filters (input_at).
  apply(1, wheel, wheel.events());
}

void FukfEstimator::apply(int j, const song::FusionMeasurement& measurement, std::size_t events) {
  if (measurement.size() == 0) return;
  if (account_update(update_local(j, measurement), events)) {
    signals_since_output_ += static_cast<int>(measurement.ranges.size());
  }
}

filter::UpdateResult FukfEstimator::update_local(int j,
                                                 const song::FusionMeasurement& measurement) {
  auto& local = (*locals_)[static_cast<std::size_t>(j)];
  const double beta = betas_(j);
  if (j != 0 || measurement.ranges.empty()) return song::update_with_measured(local, measurement);
  // The switch only chooses between S's update and the shared-scale one: nothing to watch
  // when every range takes the shared-scale update already.
  if (options_.divergence_sigmas > 0.0 && !options_.shared_scale_ranges) {
    const RangeDisagreement d = range_disagreement(local.state(), measurement);
    observe_disagreement(t_filter_, d.max_sigmas);
    if (few_tags_) observe_residual_drift(d.signed_sigmas);
  }
  if (!(options_.shared_scale_ranges || shared_scale_active_) || beta >= 1.0) {
    return song::update_with_measured(local, measurement);
  }
  // Not in S (shared_scale_ranges, or the divergence switch): S eq. (34) gives local filter 1
  // P / beta1, and with beta1 = 0.05 its sigma points lie sqrt(20) x farther out than the
  // shared uncertainty, on both sides of the tags, where a range is far from linear: the
  // ranges are starved (docs/methods/fukf.md "Long tunnels").
  return shared_scale_update(local, measurement, beta, options_.sigma_points);
}

void FukfEstimator::observe_disagreement(double t, double sigmas) {
  if (disagreement_count_ == disagreement_.size()) {  // full: double the ring, oldest first
    std::vector<Disagreement> grown(std::max<std::size_t>(16, 2 * disagreement_.size()));
    for (std::size_t i = 0; i < disagreement_count_; ++i) {
      grown[i] = disagreement_[(disagreement_head_ + i) % disagreement_.size()];
    }
    disagreement_ = std::move(grown);
    disagreement_head_ = 0;
    disagreement_scratch_.resize(disagreement_.size());
  }
  const std::size_t capacity = disagreement_.size();
  disagreement_[(disagreement_head_ + disagreement_count_) % capacity] = {t, sigmas};
  ++disagreement_count_;
  while (disagreement_[disagreement_head_].t < t - options_.divergence_window_s) {
    disagreement_head_ = (disagreement_head_ + 1) % capacity;
    --disagreement_count_;
  }
  if (disagreement_count_ < static_cast<std::size_t>(options_.divergence_min_updates)) return;
  // The median, not the mean: one outlier reading (+20 dB: a range far too short) must not
  // switch; an estimate that has left its tags disagrees with most of them. (The order
  // statistic does not depend on the order of the values.)
  for (std::size_t i = 0; i < disagreement_count_; ++i) {
    disagreement_scratch_[i] = disagreement_[(disagreement_head_ + i) % capacity].sigmas;
  }
  const auto first = disagreement_scratch_.begin();
  const auto last = first + static_cast<std::ptrdiff_t>(disagreement_count_);
  const auto middle = first + static_cast<std::ptrdiff_t>(disagreement_count_ / 2);
  std::nth_element(first, middle, last);
  const double median = *middle;
  if (!shared_scale_active_ && median > options_.divergence_sigmas) shared_scale_active_ = true;
  if (shared_scale_active_ && median < options_.recovered_sigmas) {
    shared_scale_active_ = false;
    residual_cusum_ = 0.0;
  }
}

void FukfEstimator::observe_residual_drift(double signed_sigmas) {
  if (options_.divergence_cusum_limit <= 0.0) return;
  // Page's one-sided CUSUM: the ranges say, update after update, that the estimate is
  // farther from the tags it reads than it is, by more than the drift allowance. The
  // median rule needs half of its 20 s window to disagree; this sums the evidence as it
  // comes, so a steady disagreement of a few sigma engages within a few updates.
  residual_cusum_ =
      std::max(0.0, residual_cusum_ + signed_sigmas - options_.divergence_cusum_drift);
  if (residual_cusum_ > options_.divergence_cusum_limit) shared_scale_active_ = true;
}

void FukfEstimator::update_group(const song::FusionMeasurement& rows, const io::GnssRecord* gnss) {
  if (gnss) update_gnss((*locals_)[0], *gnss);  // the position sensors' filter
  if (!options_.common.sequential_updates) {
    song::FusionMeasurement rfid;  // local filter 1, S eq. (19)
    rfid.geometry = rows.geometry;
    rfid.ranges = rows.ranges;
    apply(0, rfid, rfid.ranges.size());
    const song::FusionMeasurement vehicle = vehicle_rows(rows);  // local filter 2, S eq. (20)
    apply(1, vehicle, vehicle.events());
    return;
  }
  for_each_row(rows, [&](const song::FusionMeasurement& row, bool is_vehicle) {
    apply(is_vehicle ? 1 : 0, row, 1);
  });
}

void FukfEstimator::update_zero_velocity(const song::FusionMeasurement& zero_velocity) {
  static_cast<void>(song::update_with_measured((*locals_)[1], zero_velocity));
}

void FukfEstimator::keep_position_covariance(const Eigen::Matrix2d& floor) {
  for (int j = 0; j < 2; ++j) {
    auto& local = (*locals_)[static_cast<std::size_t>(j)];
    const auto raised = song::position_covariance_at_least(local.covariance(), floor / betas_(j));
    if (raised) local.reset(local.state(), *raised);
  }
}

std::optional<Estimate> FukfEstimator::estimate_at(double t) {
  if (!locals_) return std::nullopt;
  predict_to(t);  // both local filters to the fusion time
  const std::array<filter::LocalEstimate<song::kStateDim>, 2> locals = {
      filter::LocalEstimate<song::kStateDim>{(*locals_)[0].state(), (*locals_)[0].covariance()},
      filter::LocalEstimate<song::kStateDim>{(*locals_)[1].state(), (*locals_)[1].covariance()}};
  const auto fused = filter::fuse_estimates<song::kStateDim>(
      locals, [](int i) { return song::MotionModel::is_angle(i); });  // S eq. (36)-(37)
  if (!fused.ok()) {
    // Keep the better-conditioned local estimate and restart both from it.
    share((*locals_)[1].state(), P0_, betas_);
    return std::nullopt;
  }
  // S §5.4's rule on the number of tags measured in the last RFID cycle.
  std::vector<io::TagId> tags;
  for (const auto& range : recent_ranges(t, options_.beta_window_s)) tags.push_back(range.tag_id);
  std::sort(tags.begin(), tags.end());
  const auto distinct = std::unique(tags.begin(), tags.end()) - tags.begin();
  const Eigen::Vector2d betas =
      distinct < options_.tag_threshold ? options_.beta_few_tags : options_.beta_many_tags;
  few_tags_ = distinct < options_.tag_threshold;
  share(fused.x, fused.P, betas);  // reset from the master, S eq. (34)
  Estimate estimate = song::make_estimate(
      t, fused.x, fused.P, options_.common.geometry.vehicle_height_m, signals_since_output_);
  signals_since_output_ = 0;
  return estimate;
}

std::unique_ptr<Estimator> make_fukf_estimator(const EstimatorContext& context,
                                               const YAML::Node& config) {
  return std::make_unique<FukfEstimator>(context, FukfOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
