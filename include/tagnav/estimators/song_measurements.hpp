#pragma once
/// \file
/// The measurement models of the Song methods: the range model of S eq. (14) with lever arm
/// and heights, the stacked measurement of the 5-state filters (ranges, wheel, compass;
/// S eq. 17, 19, 20) and the ranges of RFID-EKF's 2-state model (S eq. 10–15). Inline: the
/// filters evaluate them at every update (issue 17).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::estimators::song {

/// One range from an antenna to a tag (converted from RSSI, or measured by a ranging radio).
struct RangeObservation {
  io::TagId tag_id = 0;
  Eigen::Vector3d p_tag_enu = Eigen::Vector3d::Zero();       ///< [m]
  Eigen::Vector3d p_antenna_body = Eigen::Vector3d::Zero();  ///< lever arm [m]
  double range_m = 0.0;                                      ///< measured range [m]
  double sigma_m = 1.0;                                      ///< 1σ [m]
};

/// Geometry settings of the range model.
struct RangeGeometry {
  double vehicle_height_m = 0.0;  ///< ENU z of the vehicle centre (the state is 2-D)
  bool horizontal = false;        ///< true: S's 2-D distance (ignore heights)
};

/// Predicted range and its gradient with respect to (pe, pn, ψ). The antenna sits at
/// [pe, pn, z_v] + R_z(ψ) p_antenna_body. S eq. (14)/(17) is the special case of a zero
/// lever arm and equal heights.
struct RangePrediction {
  double range_m = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  ///< [∂/∂pe, ∂/∂pn, ∂/∂ψ]
};

/// Floor on a predicted range [m] so that its gradient stays finite (tag exactly at the
/// antenna).
inline constexpr double kMinPredictedRangeM = 1e-9;

/// The range prediction with c = cos ψ, s = sin ψ given: one sincos shared by every row of a
/// stacked measurement at one state (the same values as predict_range(..., yaw, ...)).
[[nodiscard]] inline RangePrediction predict_range_cs(const RangeObservation& range, double pe,
                                                      double pn, double c, double s,
                                                      const RangeGeometry& geometry) {
  const Eigen::Vector3d& l = range.p_antenna_body;
  const double ax = pe + c * l.x() - s * l.y();
  const double ay = pn + s * l.x() + c * l.y();
  const double dx = ax - range.p_tag_enu.x();
  const double dy = ay - range.p_tag_enu.y();
  const double dz =
      geometry.horizontal ? 0.0 : geometry.vehicle_height_m + l.z() - range.p_tag_enu.z();
  RangePrediction prediction;
  prediction.range_m = std::sqrt(dx * dx + dy * dy + dz * dz);  // S eq. (14), 3-D
  const double r = std::max(prediction.range_m, kMinPredictedRangeM);
  const double dax_dyaw = -s * l.x() - c * l.y();
  const double day_dyaw = c * l.x() - s * l.y();
  prediction.gradient = Eigen::Vector3d(dx / r, dy / r, (dx * dax_dyaw + dy * day_dyaw) / r);
  return prediction;
}

/// Predicted range from antenna to tag at the vehicle pose (pe, pn, ψ = yaw), S eq. (14).
/// cos ψ, sin ψ by filter::cos_sin, as every Song model row (within 1 ulp of std::cos/sin).
[[nodiscard]] inline RangePrediction predict_range(const RangeObservation& range, double pe,
                                                   double pn, double yaw,
                                                   const RangeGeometry& geometry) {
  const filter::CosSin cos_sin_yaw = filter::cos_sin(yaw);
  return predict_range_cs(range, pe, pn, cos_sin_yaw.c, cos_sin_yaw.s, geometry);
}

/// Only the range of predict_range_cs (no gradient): the UKF's per-sigma-point prediction.
[[nodiscard]] inline double predicted_range_cs(const RangeObservation& range, double pe, double pn,
                                               double c, double s, const RangeGeometry& geometry) {
  const Eigen::Vector3d& l = range.p_antenna_body;
  const double dx = pe + c * l.x() - s * l.y() - range.p_tag_enu.x();
  const double dy = pn + s * l.x() + c * l.y() - range.p_tag_enu.y();
  const double dz =
      geometry.horizontal ? 0.0 : geometry.vehicle_height_m + l.z() - range.p_tag_enu.z();
  return std::sqrt(dx * dx + dy * dy + dz * dz);  // S eq. (14), 3-D
}

/// Stacked measurement on the 5-state model: ranges (S eq. 17/19), then the wheel speed
/// ve cos ψ + vn sin ψ (S eq. 17/20), then (beyond S, optional) the non-holonomic
/// pseudo-measurement −ve sin ψ + vn cos ψ = 0, then the compass ψ (an angle row).
struct FusionMeasurement {
  std::vector<RangeObservation> ranges;
  RangeGeometry geometry;
  bool has_wheel = false;
  double wheel_speed_mps = 0.0;
  double wheel_sigma_mps = 0.1;
  /// Not in S: a car does not slide sideways, so the velocity component perpendicular to ψ
  /// is measured as 0 with σ `nonholonomic_sigma_mps`. The 5-state model otherwise leaves
  /// that component unobserved (the wheel row sees only the component along ψ).
  bool has_nonholonomic = false;
  double nonholonomic_sigma_mps = 0.2;
  bool has_compass = false;
  double compass_yaw_rad = 0.0;
  double compass_sigma_rad = 0.035;

  [[nodiscard]] Eigen::Index size() const {
    return static_cast<Eigen::Index>(ranges.size()) + (has_wheel ? 1 : 0) +
           (has_nonholonomic ? 1 : 0) + (has_compass ? 1 : 0);
  }
  /// Input events behind the rows (size() without the pseudo-measurement row).
  [[nodiscard]] std::size_t events() const {
    return static_cast<std::size_t>(size()) - (has_nonholonomic ? 1 : 0);
  }
  [[nodiscard]] bool is_angle(Eigen::Index row) const { return has_compass && row == size() - 1; }

  // The model into storage of size() rows (filter::InPlaceDifferentiableMeasurementModel).
  // Every row at one state shares one cos ψ, sin ψ (the same values as evaluating them per
  // row, issue 17: they were one sincos per row and per call), from filter::cos_sin (inline,
  // within 1 ulp of std::cos / std::sin; the library call was 16 % of the EKF's step).
  void predict_into(const State& x, Eigen::Ref<Eigen::VectorXd> z) const {
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    predict_into_cs(x, cos_sin_yaw.c, cos_sin_yaw.s, z);
  }
  void jacobian_into(const State& x, Eigen::Ref<filter::MeasurementJacobian<kStateDim>> H) const {
    H.setZero();
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    const double c = cos_sin_yaw.c;
    const double s = cos_sin_yaw.s;
    Eigen::Index row = 0;
    for (const auto& range : ranges) {
      const RangePrediction p = predict_range_cs(range, x(kPe), x(kPn), c, s, geometry);
      H(row, kPe) = p.gradient(0);
      H(row, kPn) = p.gradient(1);
      H(row, kYaw) = p.gradient(2);
      ++row;
    }
    vehicle_jacobian_rows(x, c, s, H, row);
  }
  /// h(x) and H together (filter::FusedMeasurementModel; H zero-filled on entry): one sincos
  /// and one range evaluation per row for both; the same values as predict_into() and
  /// jacobian_into().
  TAGNAV_FILTER_INLINE void predict_jacobian_into(
      const State& x, Eigen::Ref<Eigen::VectorXd> z,
      Eigen::Ref<filter::MeasurementJacobian<kStateDim>> H) const {
    const filter::CosSin cos_sin_yaw = filter::cos_sin(x(kYaw));
    const double c = cos_sin_yaw.c;
    const double s = cos_sin_yaw.s;
    Eigen::Index row = 0;
    for (const auto& range : ranges) {
      const RangePrediction p = predict_range_cs(range, x(kPe), x(kPn), c, s, geometry);
      z(row) = p.range_m;
      H(row, kPe) = p.gradient(0);
      H(row, kPn) = p.gradient(1);
      H(row, kYaw) = p.gradient(2);
      ++row;
    }
    vehicle_predict_rows(x, c, s, z, row);
    vehicle_jacobian_rows(x, c, s, H, row);
  }
  /// h of every UKF sigma point (the columns of `points`, MerweSigmaPoints' layout χ0, χ0 + δ_i,
  /// χ0 − δ_i) into the columns of Z (size() rows; filter::BatchMeasurementModel). The minus
  /// point's cos ψ, sin ψ follow from χ0's by angle addition with cos δ, sin δ of the pair
  /// (MotionModel::predict_points, pair_cos_sin_small_delta: polynomials for |δ| ≤ 0.5 rad,
  /// else one sincos per pair): 1 sincos instead of 11. Equal to predict_into() column by
  /// column up to round-off.
  template <typename DerivedZ>
  void predict_points_into(const Eigen::Matrix<double, kStateDim, 2 * kStateDim + 1>& points,
                           Eigen::MatrixBase<DerivedZ>& Z) const {
    const filter::CosSin cos_sin_yaw = filter::cos_sin(points(kYaw, 0));
    const double c0 = cos_sin_yaw.c;
    const double s0 = cos_sin_yaw.s;
    predict_column_cs(points, 0, c0, s0, Z);
    for (int i = 0; i < kStateDim; ++i) {
      const int plus = 1 + i;
      const int minus = 1 + kStateDim + i;
      const PairCosSin cs = pair_cos_sin_small_delta(points(kYaw, 0), c0, s0, points(kYaw, plus),
                                                     points(kYaw, minus));
      predict_column_cs(points, plus, cs.c_plus, cs.s_plus, Z);
      predict_column_cs(points, minus, cs.c_minus, cs.s_minus, Z);
    }
  }
  TAGNAV_FILTER_INLINE void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const {
    R.setZero();
    Eigen::Index row = 0;
    for (const auto& range : ranges) {
      R(row, row) = range.sigma_m * range.sigma_m;
      ++row;
    }
    if (has_wheel) {
      R(row, row) = wheel_sigma_mps * wheel_sigma_mps;
      ++row;
    }
    if (has_nonholonomic) {
      R(row, row) = nonholonomic_sigma_mps * nonholonomic_sigma_mps;
      ++row;
    }
    if (has_compass) R(row, row) = compass_sigma_rad * compass_sigma_rad;
  }
  /// z in the same row order.
  void measured_into(Eigen::Ref<Eigen::VectorXd> z) const {
    Eigen::Index row = 0;
    for (const auto& range : ranges) z(row++) = range.range_m;
    if (has_wheel) z(row++) = wheel_speed_mps;
    if (has_nonholonomic) z(row++) = 0.0;  // no sideways slip
    if (has_compass) z(row++) = compass_yaw_rad;
  }

  // The same as new objects (filter::DifferentiableMeasurementModel).
  [[nodiscard]] Eigen::VectorXd predict(const State& x) const {
    Eigen::VectorXd z(size());
    predict_into(x, z);
    return z;
  }
  [[nodiscard]] filter::MeasurementJacobian<kStateDim> jacobian(const State& x) const {
    filter::MeasurementJacobian<kStateDim> H(size(), kStateDim);
    jacobian_into(x, H);
    return H;
  }
  [[nodiscard]] Eigen::MatrixXd noise() const {
    Eigen::MatrixXd R(size(), size());
    noise_into(R);
    return R;
  }
  [[nodiscard]] Eigen::VectorXd measured() const {
    Eigen::VectorXd z(size());
    measured_into(z);
    return z;
  }

 private:
  template <typename DerivedX, typename VecZ>
  void predict_into_cs(const Eigen::MatrixBase<DerivedX>& x, double c, double s, VecZ&& z) const {
    Eigen::Index row = 0;
    for (const auto& range : ranges) {
      z(row++) = predicted_range_cs(range, x(kPe), x(kPn), c, s, geometry);
    }
    vehicle_predict_rows(x, c, s, z, row);
  }
  template <typename DerivedZ>
  void predict_column_cs(const Eigen::Matrix<double, kStateDim, 2 * kStateDim + 1>& points,
                         int column, double c, double s, Eigen::MatrixBase<DerivedZ>& Z) const {
    predict_into_cs(points.col(column), c, s, Z.col(column));
  }
  // The wheel (S eq. 17), lateral (not in S) and compass rows after the ranges, from `row` on.
  template <typename DerivedX, typename VecZ>
  void vehicle_predict_rows(const Eigen::MatrixBase<DerivedX>& x, double c, double s, VecZ&& z,
                            Eigen::Index row) const {
    if (has_wheel) z(row++) = x(kVe) * c + x(kVn) * s;  // S eq. 17
    // Lateral velocity in the body frame (not in S).
    if (has_nonholonomic) z(row++) = -x(kVe) * s + x(kVn) * c;
    if (has_compass) z(row++) = x(kYaw);
  }
  template <typename MatH>
  void vehicle_jacobian_rows(const State& x, double c, double s, MatH& H, Eigen::Index row) const {
    if (has_wheel) {
      H(row, kVe) = c;
      H(row, kVn) = s;
      H(row, kYaw) = -x(kVe) * s + x(kVn) * c;
      ++row;
    }
    if (has_nonholonomic) {
      H(row, kVe) = -s;
      H(row, kVn) = c;
      H(row, kYaw) = -x(kVe) * c - x(kVn) * s;
      ++row;
    }
    if (has_compass) H(row, kYaw) = 1.0;
  }
};

/// Ranges on the 2-state [pe, pn] model of RFID-EKF (S eq. 10–15). The lever arm is rotated
/// by a known heading `yaw_rad` (latest compass, or 0 with no compass).
struct PositionRangeMeasurement {
  std::vector<RangeObservation> ranges;
  RangeGeometry geometry;
  double yaw_rad = 0.0;

  [[nodiscard]] Eigen::Index size() const { return static_cast<Eigen::Index>(ranges.size()); }
  [[nodiscard]] bool is_angle(Eigen::Index) const { return false; }

  void predict_into(const filter::Vector<2>& x, Eigen::Ref<Eigen::VectorXd> z) const {
    for (Eigen::Index i = 0; i < size(); ++i) {
      z(i) =
          predict_range(ranges[static_cast<std::size_t>(i)], x(0), x(1), yaw_rad, geometry).range_m;
    }
  }
  /// S §4.2's H with the erratum fixed: second column (pn − y_i)/D_i.
  void jacobian_into(const filter::Vector<2>& x,
                     Eigen::Ref<filter::MeasurementJacobian<2>> H) const {
    for (Eigen::Index i = 0; i < size(); ++i) {
      const RangePrediction p =
          predict_range(ranges[static_cast<std::size_t>(i)], x(0), x(1), yaw_rad, geometry);
      H(i, 0) = p.gradient(0);  // (pe − x_i)/D_i
      H(i, 1) = p.gradient(1);  // (pn − y_i)/D_i (S §4.2 prints pe here: erratum)
    }
  }
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const {
    R.setZero();
    for (Eigen::Index i = 0; i < size(); ++i) {
      const double sigma = ranges[static_cast<std::size_t>(i)].sigma_m;
      R(i, i) = sigma * sigma;
    }
  }
  void measured_into(Eigen::Ref<Eigen::VectorXd> z) const {
    for (Eigen::Index i = 0; i < size(); ++i) z(i) = ranges[static_cast<std::size_t>(i)].range_m;
  }

  [[nodiscard]] Eigen::VectorXd predict(const filter::Vector<2>& x) const {
    Eigen::VectorXd z(size());
    predict_into(x, z);
    return z;
  }
  [[nodiscard]] filter::MeasurementJacobian<2> jacobian(const filter::Vector<2>& x) const {
    filter::MeasurementJacobian<2> H(size(), 2);
    jacobian_into(x, H);
    return H;
  }
  [[nodiscard]] Eigen::MatrixXd noise() const {
    Eigen::MatrixXd R(size(), size());
    noise_into(R);
    return R;
  }
  [[nodiscard]] Eigen::VectorXd measured() const {
    Eigen::VectorXd z(size());
    measured_into(z);
    return z;
  }
};

/// A GNSS position fix on a state whose first two components are [pe, pn] (the 5-state of
/// the fusion filters and RFID-EKF's 2-state): z = [e, n] of the fix, h(x) = [pe, pn],
/// R = σ² I. Not in S (S has no GNSS; issue 12: the tunnel is a GNSS outage).
template <int N>
struct GnssPositionMeasurement {
  Eigen::Vector2d position_enu = Eigen::Vector2d::Zero();  ///< [m]
  double sigma_m = 3.0;                                    ///< 1σ per horizontal axis [m]

  [[nodiscard]] Eigen::Index size() const { return 2; }
  [[nodiscard]] bool is_angle(Eigen::Index) const { return false; }
  void predict_into(const filter::Vector<N>& x, Eigen::Ref<Eigen::VectorXd> z) const {
    z(0) = x(0);
    z(1) = x(1);
  }
  void jacobian_into(const filter::Vector<N>&, Eigen::Ref<filter::MeasurementJacobian<N>> H) const {
    H.setZero();
    H(0, 0) = 1.0;
    H(1, 1) = 1.0;
  }
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const {
    R.setZero();
    R(0, 0) = R(1, 1) = sigma_m * sigma_m;
  }
  void measured_into(Eigen::Ref<Eigen::VectorXd> z) const { z = position_enu; }
  [[nodiscard]] Eigen::VectorXd predict(const filter::Vector<N>& x) const {
    return x.template head<2>();
  }
  [[nodiscard]] filter::MeasurementJacobian<N> jacobian(const filter::Vector<N>& x) const {
    filter::MeasurementJacobian<N> H(2, N);
    jacobian_into(x, H);
    return H;
  }
  [[nodiscard]] Eigen::MatrixXd noise() const {
    Eigen::MatrixXd R(2, 2);
    noise_into(R);
    return R;
  }
  [[nodiscard]] Eigen::VectorXd measured() const { return position_enu; }
  /// Normalised innovation squared against the prior (x, P): y^T (P_pp + R)^-1 y, y = z − h(x);
  /// χ²-distributed with 2 degrees of freedom for a consistent fix.
  [[nodiscard]] double nis(const filter::Vector<N>& x, const filter::Matrix<N>& P) const {
    const Eigen::Vector2d y = position_enu - x.template head<2>();
    const Eigen::Matrix2d S =
        P.template topLeftCorner<2, 2>() + sigma_m * sigma_m * Eigen::Matrix2d::Identity();
    const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
    // S^-1 of a 2 x 2 SPD matrix in closed form.
    return (S(1, 1) * y(0) * y(0) - 2.0 * S(0, 1) * y(0) * y(1) + S(0, 0) * y(1) * y(1)) / det;
  }
};

/// The χ² gate of a 2-degree-of-freedom statistic at probability p in (0, 1): −2 ln(1 − p)
/// (the χ²₂ distribution is exponential with mean 2).
[[nodiscard]] inline double chi_square_2dof_gate(double p) { return -2.0 * std::log1p(-p); }

/// filter.update(measurement, measurement.measured()) with z on the stack when it has at
/// most filter::kMaxStackRows rows (no heap allocation per update).
template <class Filter, class Measurement>
[[nodiscard]] filter::UpdateResult update_with_measured(Filter& filter,
                                                        const Measurement& measurement) {
  const Eigen::Index rows = measurement.size();
  if (rows > filter::kMaxStackRows) return filter.update(measurement, measurement.measured());
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, filter::kMaxStackRows, 1> z(rows);
  measurement.measured_into(z);
  return filter.update(measurement, z);
}

}  // namespace tagnav::estimators::song
