#include "tagnav/estimators/togashi_geometry.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::togashi {
namespace {

// Relative weights below this are set to zero: the smallest-product pair always has relative
// weight 1, so a term this small changes X' by less than 1e-200 of a metre, and flushing it
// keeps the loop away from denormal arithmetic (which is ~100x slower on x86).
constexpr double kNegligibleRelativeWeight = 1e-200;

Eigen::Matrix2d rotation_2d(double yaw) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  Eigen::Matrix2d rotation;
  rotation << c, -s, s, c;
  return rotation;
}

}  // namespace

PairPoint pairwise_point(const Eigen::Vector3d& p_a, double d_a, const Eigen::Vector3d& p_b,
                         double d_b, double min_separation_m) {
  PairPoint result;
  if (!std::isfinite(d_a) || !std::isfinite(d_b) || d_a < 0.0 || d_b < 0.0) {
    result.status = PairStatus::kInvalidDistance;
    return result;
  }
  const Eigen::Vector3d direction = p_b - p_a;
  const double length = direction.norm();
  result.length_m = length;
  if (!(length >= min_separation_m)) {
    result.status = PairStatus::kCoincidentTags;
    return result;
  }
  // T eq. (3): the radical plane {p : |p - P_a|^2 - d_a^2 = |p - P_b|^2 - d_b^2} meets the line
  // P_a + x u at x = (d_a^2 - d_b^2 + L^2) / (2L). The paper's two cases (internal/external
  // dividing point) are this one formula with 0 <= x <= L or not.
  const double x = (d_a * d_a - d_b * d_b + length * length) / (2.0 * length);
  result.x_m = x;
  result.point = p_a + (x / length) * direction;
  result.internal = x >= 0.0 && x <= length;
  result.circles_intersect = std::abs(d_a - d_b) <= length && length <= d_a + d_b;
  return result;
}

void WeightingOptions::validate() const {
  if (!(epsilon_m > 0.0) || !std::isfinite(epsilon_m)) {
    throw Error("", 0, "epsilon_m",
                "must be a finite number > 0 [m], got " + std::to_string(epsilon_m));
  }
  if (max_exponent < 1) {
    throw Error("", 0, "max_exponent", "must be >= 1, got " + std::to_string(max_exponent));
  }
}

std::vector<double> dynamic_weights(std::span<const double> log_distance_products,
                                    double exponent) {
  std::vector<double> weights(log_distance_products.size());
  if (weights.empty()) return weights;
  const double l_min =
      *std::min_element(log_distance_products.begin(), log_distance_products.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    TAGNAV_CHECK(std::isfinite(log_distance_products[i]), "log distance product must be finite");
    // (d_a d_b)^(-m) / (d_a d_b)_min^(-m) = exp(-m (l_i - l_min)) in (0, 1]: log-sum-exp shift.
    weights[i] = std::exp(-exponent * (log_distance_products[i] - l_min));
    sum += weights[i];
  }
  for (double& weight : weights) weight /= sum;  // sum >= 1: the minimum term is exactly 1
  return weights;
}

WeightingResult dynamic_weighting(std::span<const Eigen::Vector3d> points,
                                  std::span<const double> log_distance_products,
                                  const WeightingOptions& options,
                                  std::vector<double>* final_weights) {
  TAGNAV_CHECK(points.size() == log_distance_products.size(),
               "one log distance product per pair-wise point");
  WeightingResult result;
  const std::size_t count = points.size();
  if (count == 0) return result;

  double l_min = std::numeric_limits<double>::infinity();
  for (const double l : log_distance_products) {
    TAGNAV_CHECK(std::isfinite(l), "log distance product must be finite");
    l_min = std::min(l_min, l);
  }
  // factor_i = exp(l_min - l_i) and relative_i = factor_i^m: the weights of eq. (4) shifted by
  // the largest one (log-sum-exp), so the sum stays in [1, |Z|] for every m. Coordinates are
  // kept as separate arrays so the per-step loop is plain multiply-adds.
  std::vector<double> factor(count);
  std::vector<double> relative(count, 1.0);
  std::vector<double> xs(count), ys(count), zs(count);
  for (std::size_t i = 0; i < count; ++i) {
    factor[i] = std::exp(l_min - log_distance_products[i]);
    xs[i] = points[i].x();
    ys[i] = points[i].y();
    zs[i] = points[i].z();
  }

  auto weighted_mean = [&]() {
    double sx = 0.0, sy = 0.0, sz = 0.0, weight_sum = 0.0;
    for (std::size_t i = 0; i < count; ++i) {
      sx += relative[i] * xs[i];
      sy += relative[i] * ys[i];
      sz += relative[i] * zs[i];
      weight_sum += relative[i];
    }
    return Eigen::Vector3d(sx / weight_sum, sy / weight_sum, sz / weight_sum);
  };
  auto export_weights = [&]() {
    if (final_weights == nullptr) return;
    const double total = std::accumulate(relative.begin(), relative.end(), 0.0);
    final_weights->resize(count);
    for (std::size_t i = 0; i < count; ++i) (*final_weights)[i] = relative[i] / total;
  };

  Eigen::Vector3d previous = weighted_mean();  // X'(0): plain mean
  result.valid = true;
  result.point = previous;
  for (int m = 1; m <= options.max_exponent; ++m) {
    for (std::size_t i = 0; i < count; ++i) relative[i] *= factor[i];
    // Every 16 steps: flush negligible weights (no factor exceeds 1, so they only shrink).
    if (m % 16 == 0) {
      for (double& weight : relative) weight = weight < kNegligibleRelativeWeight ? 0.0 : weight;
    }
    const Eigen::Vector3d current = weighted_mean();
    result.last_step_m = (current - previous).norm();
    result.point = current;
    result.exponent = m;
    if (result.last_step_m < options.epsilon_m) {
      result.converged = true;
      export_weights();
      return result;
    }
    previous = current;
  }
  export_weights();
  return result;
}

CentreResult centre_from_antenna_pairs(std::span<const Eigen::Vector3d> antennas_enu,
                                       std::span<const Eigen::Vector3d> lever_arms_body) {
  TAGNAV_CHECK(antennas_enu.size() == lever_arms_body.size(), "one lever arm per antenna estimate");
  CentreResult result;
  const std::size_t count = antennas_enu.size();
  Eigen::Vector3d centre_sum = Eigen::Vector3d::Zero();
  double sin_sum = 0.0;
  double cos_sum = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    for (std::size_t j = i + 1; j < count; ++j) {
      const Eigen::Vector2d body_baseline = (lever_arms_body[j] - lever_arms_body[i]).head<2>();
      const Eigen::Vector2d enu_baseline = (antennas_enu[j] - antennas_enu[i]).head<2>();
      if (body_baseline.norm() < kMinBaselineM || enu_baseline.norm() < kMinBaselineM) {
        ++result.pairs_skipped;
        continue;
      }
      // Rigid 2-point alignment (Fig. 4a's candidate N_ij): the yaw turning the body baseline
      // onto the estimated one, the translation matching the mid-points.
      const double yaw = std::atan2(enu_baseline.y(), enu_baseline.x()) -
                         std::atan2(body_baseline.y(), body_baseline.x());
      const Eigen::Vector2d mid_enu = 0.5 * (antennas_enu[i] + antennas_enu[j]).head<2>();
      const Eigen::Vector2d mid_body = 0.5 * (lever_arms_body[i] + lever_arms_body[j]).head<2>();
      const Eigen::Vector2d candidate_xy = mid_enu - rotation_2d(yaw) * mid_body;
      const double candidate_z = 0.5 * ((antennas_enu[i].z() - lever_arms_body[i].z()) +
                                        (antennas_enu[j].z() - lever_arms_body[j].z()));
      centre_sum += Eigen::Vector3d(candidate_xy.x(), candidate_xy.y(), candidate_z);
      sin_sum += std::sin(yaw);
      cos_sum += std::cos(yaw);
      ++result.pairs_used;
    }
  }
  if (result.pairs_used == 0) return result;
  result.valid = true;
  result.centre = centre_sum / static_cast<double>(result.pairs_used);  // T eq. (5)
  result.yaw = math::wrap_angle(std::atan2(sin_sum, cos_sum));
  return result;
}

CentreResult centre_from_rigid_fit(std::span<const Eigen::Vector3d> antennas_enu,
                                   std::span<const Eigen::Vector3d> lever_arms_body) {
  TAGNAV_CHECK(antennas_enu.size() == lever_arms_body.size(), "one lever arm per antenna estimate");
  CentreResult result;
  const std::size_t count = antennas_enu.size();
  if (count < 2) return result;
  Eigen::Vector3d mean_enu = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_body = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    mean_enu += antennas_enu[k];
    mean_body += lever_arms_body[k];
  }
  mean_enu /= static_cast<double>(count);
  mean_body /= static_cast<double>(count);
  double cross = 0.0;
  double dot = 0.0;
  double body_spread = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    const Eigen::Vector2d b = (lever_arms_body[k] - mean_body).head<2>();
    const Eigen::Vector2d e = (antennas_enu[k] - mean_enu).head<2>();
    cross += b.x() * e.y() - b.y() * e.x();
    dot += b.x() * e.x() + b.y() * e.y();
    body_spread += b.squaredNorm();
  }
  if (body_spread < kMinBaselineM * kMinBaselineM || std::hypot(cross, dot) == 0.0) return result;
  // Minimises sum |R b~_k - e~_k|^2 over planar rotations R (Umeyama 1991 without scale).
  result.yaw = math::wrap_angle(std::atan2(cross, dot));
  const Eigen::Vector2d centre_xy =
      mean_enu.head<2>() - rotation_2d(result.yaw) * mean_body.head<2>();
  result.centre = Eigen::Vector3d(centre_xy.x(), centre_xy.y(), mean_enu.z() - mean_body.z());
  result.valid = true;
  result.pairs_used = count * (count - 1) / 2;
  return result;
}

RigidTransform3 rigid_fit_3d(std::span<const Eigen::Vector3d> enu_points,
                             std::span<const Eigen::Vector3d> body_points) {
  TAGNAV_CHECK(enu_points.size() == body_points.size(), "one body point per ENU point");
  RigidTransform3 result;
  const std::size_t count = enu_points.size();
  if (count < 3) return result;
  Eigen::Vector3d mean_enu = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_body = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    mean_enu += enu_points[k];
    mean_body += body_points[k];
  }
  mean_enu /= static_cast<double>(count);
  mean_body /= static_cast<double>(count);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    covariance += (body_points[k] - mean_body) * (enu_points[k] - mean_enu).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular = svd.singularValues();
  // Collinear points leave the rotation about their line free: the second singular value
  // vanishes. 1e-9 relative is far above round-off and far below any real antenna spread.
  constexpr double kCollinearRelative = 1e-9;
  if (!(singular(0) > 0.0) || singular(1) < kCollinearRelative * singular(0)) return result;
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0) correction(2, 2) = -1.0;
  result.R_body_to_enu = svd.matrixV() * correction * svd.matrixU().transpose();
  result.translation = mean_enu - result.R_body_to_enu * mean_body;
  result.valid = true;
  return result;
}

}  // namespace tagnav::estimators::togashi
