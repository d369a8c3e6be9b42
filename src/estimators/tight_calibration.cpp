#include "tagnav/estimators/tight_calibration.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace tagnav::estimators::tight {
namespace {

constexpr double kTrimSigmas = 3.0;
// Coefficients stay inside (−1, 1): |Γ| = 1 is a lossless surface, whose image series does
// not converge with the order.
constexpr double kMaxReflection = 0.95;
// Grid of the coarse search per coefficient (the sign of a grazing reflection off concrete or
// asphalt is negative; 0 = the surface absent).
constexpr std::array<double, 5> kGrid = {-0.8, -0.6, -0.4, -0.2, 0.0};
// Residuals are clipped here in the grid's score, so that a few deep fades do not pick the
// coefficients [dataset unit × units_per_db].
constexpr double kClipDb = 15.0;
constexpr double kHuberK = 1.5;
constexpr int kMaxIterations = 25;
constexpr double kDerivativeStep = 1e-4;  // on a coefficient of order 0.1–1
constexpr std::size_t kGridPairs = 600;

struct Residuals {
  std::vector<double> e;
  double mean = 0.0;
};

double median_abs(std::vector<double> values) {
  for (double& v : values) v = std::abs(v);
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace

CalibrationFit fit_log_distance(const std::vector<CalibrationPair>& pairs, RssiLaw& law) {
  CalibrationFit fit;
  double r1 = 0.0;
  double n = 0.0;
  double sigma = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 2; ++round) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, count = 0;
    for (const CalibrationPair& q : pairs) {
      const double x = -10.0 * std::log10(q.distance_m);
      const double y = q.rssi - q.r1_offset;
      if (round > 0 && std::abs(y - (r1 + n * x)) > kTrimSigmas * sigma) continue;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      ++count;
    }
    const double det = count * sxx - sx * sx;
    if (count < static_cast<double>(kMinCalibrationPairs) || !(det > 0.0)) return fit;
    n = (count * sxy - sx * sy) / det;  // y = r1 + n x with x = −10 log10 d
    r1 = (sy - n * sx) / count;
    double ss = 0.0;
    for (const CalibrationPair& q : pairs) {
      const double e = q.rssi - q.r1_offset - (r1 + n * (-10.0 * std::log10(q.distance_m)));
      ss += e * e;
    }
    sigma = std::sqrt(ss / static_cast<double>(pairs.size()));
    fit.used = static_cast<std::size_t>(count);
  }
  if (!(n > 0.0) || !std::isfinite(r1)) return fit;
  law.table.clear();
  law.r1 = r1;
  law.exponent = n;
  fit.ok = true;
  fit.sigma = sigma;
  return fit;
}

CalibrationFit fit_image(const std::vector<CalibrationPair>& all, ImageLaw& law,
                         std::size_t max_pairs) {
  CalibrationFit fit;
  if (all.size() < kMinCalibrationPairs) return fit;
  std::vector<const CalibrationPair*> pairs;
  const std::size_t stride = std::max<std::size_t>(1, (all.size() + max_pairs - 1) / max_pairs);
  for (std::size_t i = 0; i < all.size(); i += stride) pairs.push_back(&all[i]);
  const std::size_t count = pairs.size();

  // The coarse grid scores on at most kGridPairs of them (125 evaluations of the sum).
  std::vector<const CalibrationPair*> grid_pairs;
  const std::size_t grid_stride = std::max<std::size_t>(1, (count + kGridPairs - 1) / kGridPairs);
  for (std::size_t i = 0; i < count; i += grid_stride) grid_pairs.push_back(pairs[i]);

  // e_j = z_j − h_j(θ) with the law's r1 replaced by 0 (r1 enters additively).
  auto residuals_of = [](const std::vector<const CalibrationPair*>& set, const ImageLaw& trial,
                         Residuals& out) {
    out.e.resize(set.size());
    double sum = 0.0;
    for (std::size_t j = 0; j < set.size(); ++j) {
      const CalibrationPair& q = *set[j];
      out.e[j] = q.rssi - q.r1_offset - evaluate_image(trial, 0.0, q.distance_m, q.link).h;
      sum += out.e[j];
    }
    out.mean = sum / static_cast<double>(set.size());
  };
  auto shape_residuals = [&](const ImageLaw& trial, Residuals& out) {
    residuals_of(pairs, trial, out);
  };

  // Coarse grid: r1 = the mean residual, score = mean clipped squared residual about it.
  ImageLaw best = law;
  double best_score = std::numeric_limits<double>::infinity();
  Residuals r;
  const double clip = kClipDb * law.units_per_db;
  for (double gw : kGrid) {
    for (double gf : kGrid) {
      for (double gc : kGrid) {
        ImageLaw trial = law;
        trial.wall_reflection = gw;
        trial.floor_reflection = gf;
        trial.ceiling_reflection = gc;
        residuals_of(grid_pairs, trial, r);
        double score = 0.0;
        for (double e : r.e) {
          const double c = std::min(std::abs(e - r.mean), clip);
          score += c * c;
        }
        if (score < best_score) {
          best_score = score;
          best = trial;
          best.r1 = r.mean;
        }
      }
    }
  }

  // Gauss–Newton (Levenberg-damped) with Huber weights on θ = [r1, Γw, Γf, Γc].
  auto coefficients = [](ImageLaw& l) -> std::array<double*, 3> {
    return {&l.wall_reflection, &l.floor_reflection, &l.ceiling_reflection};
  };
  auto robust_cost = [&](const ImageLaw& trial, double scale, std::vector<double>& e) {
    shape_residuals(trial, r);
    e = r.e;
    double cost = 0.0;
    for (double& v : e) {
      v -= trial.r1;
      const double a = std::abs(v) / scale;
      cost += a <= kHuberK ? 0.5 * a * a : kHuberK * a - 0.5 * kHuberK * kHuberK;
    }
    return cost;
  };
  std::vector<double> e;
  shape_residuals(best, r);
  for (double& v : r.e) v -= best.r1;
  const double scale = std::max(1.4826 * median_abs(r.e), 1e-6);
  double cost = robust_cost(best, scale, e);
  double damping = 1e-3;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    std::array<std::vector<double>, 3> shifted;
    for (int c = 0; c < 3; ++c) {
      ImageLaw trial = best;
      *coefficients(trial)[static_cast<std::size_t>(c)] += kDerivativeStep;
      shape_residuals(trial, r);
      shifted[static_cast<std::size_t>(c)] = r.e;
    }
    shape_residuals(best, r);
    for (std::size_t j = 0; j < count; ++j) {
      const double ej = r.e[j] - best.r1;
      Eigen::Vector4d J;  // ∂h/∂θ = −∂e/∂θ
      J(0) = 1.0;
      for (int c = 0; c < 3; ++c) {
        J(c + 1) = (r.e[j] - shifted[static_cast<std::size_t>(c)][j]) / kDerivativeStep;
      }
      const double a = std::abs(ej) / scale;
      const double w = a <= kHuberK ? 1.0 : kHuberK / a;
      A += w * J * J.transpose();
      b += w * J * ej;
    }
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      Eigen::Matrix4d D = A;
      D.diagonal() *= 1.0 + damping;
      const Eigen::Vector4d step = D.ldlt().solve(b);
      if (!step.allFinite()) break;
      ImageLaw trial = best;
      trial.r1 += step(0);
      for (int c = 0; c < 3; ++c) {
        double& g = *coefficients(trial)[static_cast<std::size_t>(c)];
        g = std::clamp(g + step(c + 1), -kMaxReflection, kMaxReflection);
      }
      std::vector<double> trial_e;
      const double trial_cost = robust_cost(trial, scale, trial_e);
      if (trial_cost < cost) {
        improved = true;
        const double gain = cost - trial_cost;
        best = trial;
        cost = trial_cost;
        damping = std::max(damping / 3.0, 1e-9);
        if (gain < 1e-6 * cost) iteration = kMaxIterations;  // converged
      } else {
        damping *= 10.0;
      }
    }
    if (!improved) break;
  }
  if (!std::isfinite(best.r1)) return fit;
  shape_residuals(best, r);
  double ss = 0.0;
  for (double v : r.e) ss += (v - best.r1) * (v - best.r1);
  law = best;
  fit.ok = true;
  fit.used = count;
  fit.sigma = std::sqrt(ss / static_cast<double>(count));
  return fit;
}

}  // namespace tagnav::estimators::tight
