// Zero-velocity detection for the togashi estimator (docs/methods/togashi.md, "Standstill").
#include "tagnav/estimators/togashi_standstill.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators::togashi {
namespace {

// A still window needs this many IMU samples (a 30 Hz IMU gives 30 in 1 s) spread over at
// least half the window, else the IMU says nothing.
constexpr std::size_t kMinImuSamples = 5;
constexpr double kMinImuSpan = 0.5;
// Gates in standard deviations of the quantity tested: a still window fails one of them with
// probability ~1e-4 (4 sigma), a false "moving" that only delays a stop by one epoch.
constexpr double kGateSigmas = 4.0;
// Samples kept beyond the window and the look-back [s]: the reference of a stop is summed once
// per epoch from the samples since the previous one, which this margin keeps for epochs up
// to 2 s apart.
constexpr double kHistoryMarginS = 1.0;

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}

bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }
bool nonnegative_finite(double value) { return value >= 0.0 && std::isfinite(value); }

// The samples of a deque sorted by time in (from, to], as an index range [first, second),
// by binary search: the windows are checked every 0.1 s over ~5 s of 100 Hz history, and a
// scan of the whole deque per check was ~5 % of a Song filter's 1-hour locate.
template <class Samples>
std::pair<std::size_t, std::size_t> in_window(const Samples& samples, double from, double to) {
  const auto later = [](double time, const auto& sample) { return time < sample.t; };
  const auto first = std::upper_bound(samples.begin(), samples.end(), from, later);
  const auto last = std::upper_bound(first, samples.end(), to, later);
  return {static_cast<std::size_t>(first - samples.begin()),
          static_cast<std::size_t>(last - samples.begin())};
}

}  // namespace

void StandstillOptions::validate() const {
  require(positive_finite(window_s), "standstill.window_s", "must be > 0 [s]");
  require(nonnegative_finite(accel_sigma_mps2), "standstill.accel_sigma_mps2",
          "must be >= 0 [m/s^2] (0 = the dataset's imu noise_sigma)");
  require(nonnegative_finite(accel_bias_mps2), "standstill.accel_bias_mps2",
          "must be >= 0 [m/s^2]");
  require(positive_finite(gyro_limit_rad_s), "standstill.gyro_limit_rad_s", "must be > 0 [rad/s]");
  require(positive_finite(max_speed_mps), "standstill.max_speed_mps", "must be > 0 [m/s]");
  require(nonnegative_finite(wheel_limit_mps), "standstill.wheel_limit_mps", "must be >= 0 [m/s]");
  require(positive_finite(reception_window_s), "standstill.reception_window_s", "must be > 0 [s]");
}

StandstillDetector::StandstillDetector(StandstillOptions options, double accel_sigma_mps2,
                                       double gravity_mps2)
    : options_(options), accel_sigma_(accel_sigma_mps2), gravity_(gravity_mps2) {
  options_.validate();
  require(positive_finite(accel_sigma_), "standstill.accel_sigma_mps2", "must be > 0 [m/s^2]");
  require(positive_finite(gravity_), "imu.gravity_mps2", "must be > 0 [m/s^2]");
}

void StandstillDetector::add(const io::ImuRecord& sample) {
  if (!std::isfinite(sample.t) || !sample.accel.allFinite() || !sample.gyro.allFinite()) return;
  if (!imu_.empty() && sample.t < imu_.back().t) return;
  imu_.push_back(sample);
  prune(sample.t);
}

void StandstillDetector::add(const io::WheelRecord& sample) {
  if (!std::isfinite(sample.t) || !std::isfinite(sample.speed)) return;
  if (!wheel_.empty() && sample.t < wheel_.back().t) return;
  wheel_.push_back({sample.t, wheel_moving_});
  if (!(std::abs(sample.speed) <= options_.wheel_limit_mps)) ++wheel_moving_;
  prune(sample.t);
}

void StandstillDetector::prune(double t) {
  const double oldest = t - options_.window_s - options_.reception_window_s - kHistoryMarginS;
  while (!imu_.empty() && imu_.front().t < oldest) imu_.pop_front();
  while (!wheel_.empty() && wheel_.front().t < oldest) wheel_.pop_front();
}

StandstillDetector::ImuStats StandstillDetector::imu_stats(double t) const {
  ImuStats stats;
  const double start = t - options_.window_s;
  double first_t = t;
  const auto [first, last] = in_window(imu_, start, t);
  for (std::size_t i = first; i < last; ++i) {
    const io::ImuRecord& sample = imu_[i];
    first_t = std::min(first_t, sample.t);
    ++stats.count;
    stats.mean_accel += sample.accel;
    stats.mean_gyro += sample.gyro;
  }
  if (stats.count < kMinImuSamples || t - first_t < kMinImuSpan * options_.window_s) {
    stats.count = 0;
    return stats;
  }
  const double n = static_cast<double>(stats.count);
  stats.mean_accel /= n;
  stats.mean_gyro /= n;
  for (std::size_t i = first; i < last; ++i) {
    stats.accel_scatter += (imu_[i].accel - stats.mean_accel).squaredNorm();
  }
  return stats;
}

StandstillDetector::Evidence StandstillDetector::imu_evidence(const ImuStats& stats) const {
  if (stats.count == 0) return Evidence::kUnknown;
  const double n = static_cast<double>(stats.count);
  const double sigma2 = accel_sigma_ * accel_sigma_;
  // |mean f| = g: the mean of n samples has noise sigma / sqrt(n) along the vertical.
  const double magnitude_gate =
      kGateSigmas * accel_sigma_ / std::sqrt(n) + options_.accel_bias_mps2;
  if (std::abs(stats.mean_accel.norm() - gravity_) > magnitude_gate) return Evidence::kMoving;
  // Constant specific force: sum |f_k - mean f|^2 / sigma^2 is chi-square with 3 (n - 1)
  // degrees of freedom (mean 3 (n - 1), variance 6 (n - 1)).
  const double dof = 3.0 * (n - 1.0);
  if (stats.accel_scatter > sigma2 * (dof + kGateSigmas * std::sqrt(2.0 * dof)))
    return Evidence::kMoving;
  if (stats.mean_gyro.norm() > options_.gyro_limit_rad_s) return Evidence::kMoving;
  if (stopped_ && !wheel_stop_ && reference_count_ > 0) {
    // A start from rest accelerates: the mean specific force leaves the one of the stop (the
    // difference of two means has variance sigma^2 (1/n + 1/n_ref) per axis).
    const Eigen::Vector3d reference = reference_sum_ / static_cast<double>(reference_count_);
    const double gate = kGateSigmas * accel_sigma_ *
                        std::sqrt(1.0 / n + 1.0 / static_cast<double>(reference_count_));
    if ((stats.mean_accel - reference).norm() > gate) return Evidence::kMoving;
  }
  return Evidence::kStill;
}

StandstillDetector::Evidence StandstillDetector::evidence(double t) const {
  const auto [first, last] = in_window(wheel_, t - options_.window_s, t);
  if (first < last) {
    const std::uint64_t through = last < wheel_.size() ? wheel_[last].moving_before : wheel_moving_;
    return through == wheel_[first].moving_before ? Evidence::kStill : Evidence::kMoving;
  }
  return imu_evidence(imu_stats(t));
}

bool StandstillDetector::update(double t, bool speed_known, double speed_mps) {
  if (!options_.enabled) return false;
  const double start = t - options_.window_s;
  const auto [wheel_first, wheel_last] = in_window(wheel_, start, t);
  const bool wheel_now = wheel_first < wheel_last;
  const Evidence now = evidence(t);
  const auto add_to_reference = [&](double from) {
    const auto [first, last] = in_window(imu_, from, t);
    for (std::size_t i = first; i < last; ++i) {
      reference_sum_ += imu_[i].accel;
      ++reference_count_;
    }
    reference_t_ = t;
  };
  if (stopped_) {
    if (now != Evidence::kStill) {
      stopped_ = false;
      reference_sum_.setZero();
      reference_count_ = 0;
      reference_t_ = 0.0;
    } else if (!wheel_stop_) {
      add_to_reference(reference_t_);
    }
    return stopped_;
  }
  const bool slow = speed_known && std::isfinite(speed_mps) && speed_mps < options_.max_speed_mps;
  if (now == Evidence::kStill && (wheel_now || slow)) {
    stopped_ = true;
    wheel_stop_ = wheel_now;
    // The stop began where the sensors became still, which may be windows before the velocity
    // in use fell below max_speed_mps: looked back window by window, up to the receptions a
    // stopped epoch uses (the earlier receptions then need no displacement either).
    since_ = start;
    reference_sum_.setZero();
    reference_count_ = 0;
    while (t - (since_ - options_.window_s) <= options_.reception_window_s + 1e-9 &&
           evidence(since_) == Evidence::kStill) {
      since_ -= options_.window_s;
    }
    reference_sum_.setZero();
    reference_count_ = 0;
    if (!wheel_stop_) add_to_reference(since_);
  }
  return stopped_;
}

}  // namespace tagnav::estimators::togashi
