#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/sigma_points.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/filter/ukf.hpp"

namespace tagnav::filter {
namespace {

void check_gate(double probability, const char* field) {
  if (!(probability >= 0.0 && probability < 1.0)) {
    throw Error(
        "", 0, field,
        "gate probability must be in [0, 1) (0 = no gating), got " + std::to_string(probability));
  }
}

}  // namespace

void EkfOptions::validate() const { check_gate(gate_probability, "gate_probability"); }

void MerweParameters::validate(int state_dim) const {
  if (!(alpha > 0.0 && alpha <= 1.0)) {
    throw Error("", 0, "alpha", "UKF alpha must be in (0, 1], got " + std::to_string(alpha));
  }
  if (!(beta >= 0.0) || !std::isfinite(beta)) {
    throw Error("", 0, "beta", "UKF beta must be finite and >= 0, got " + std::to_string(beta));
  }
  if (!(state_dim + kappa > 0.0) || !std::isfinite(kappa)) {
    throw Error("", 0, "kappa",
                "UKF kappa must satisfy n + kappa > 0 (n = " + std::to_string(state_dim) +
                    "), got " + std::to_string(kappa));
  }
}

void UkfOptions::validate(int state_dim) const {
  sigma.validate(state_dim);
  check_gate(gate_probability, "gate_probability");
}

std::string_view to_string(PredictStatus status) {
  switch (status) {
    case PredictStatus::kOk:
      return "ok";
    case PredictStatus::kNegativeDt:
      return "negative or non-finite dt";
    case PredictStatus::kNotFinite:
      return "prediction not finite";
    case PredictStatus::kCholeskyFailed:
      return "Cholesky of P failed";
    case PredictStatus::kNotPositiveDefinite:
      return "predicted covariance not positive-definite";
  }
  return "unknown";
}

std::string_view to_string(UpdateStatus status) {
  switch (status) {
    case UpdateStatus::kOk:
      return "ok";
    case UpdateStatus::kEmpty:
      return "empty measurement";
    case UpdateStatus::kDimensionMismatch:
      return "dimension mismatch";
    case UpdateStatus::kNotFinite:
      return "measurement not finite";
    case UpdateStatus::kGated:
      return "gated (chi-square)";
    case UpdateStatus::kInnovationNotPositiveDefinite:
      return "innovation covariance not positive-definite";
    case UpdateStatus::kCholeskyFailed:
      return "Cholesky of P failed";
    case UpdateStatus::kCovarianceNotPositiveDefinite:
      return "updated covariance not positive-definite";
  }
  return "unknown";
}

}  // namespace tagnav::filter
