#pragma once
/// \file
/// The ray-optical image law of the `tight` method (docs/methods/tight.md, "Image law"): in a
/// tunnel the mean received power is not a function of distance alone but the coherent sum
/// of the direct ray and its mirror images in the two walls, the road surface and the
/// ceiling [Sommerfeld/Emslie image theory; the standard ray model of road tunnels]:
///
///     F = Σ_i g_i e^{−j k L_i} / L_i,   h = r1 + u · 20 log10 |F|,
///
/// k = 2π f / c, L_i the length of image ray i, g_i the product of the reflection
/// coefficients it meets, u the dataset's RSSI units per dB (1 for dBm). The cross-section
/// (wall separation, ceiling height) is the road's (dataset.yaml `road:`), the carrier the
/// user's hardware; the few coefficients (r1, the three reflection coefficients) are what a
/// site survey or the self-calibration fits. The tunnel is unrolled along its axis (walls
/// at offsets ±W/2, floor at height 0, ceiling at H), which is exact for straight tunnels
/// and good to O(L²/R) on curves of radius R.

#include <Eigen/Core>
#include <array>

#include "tagnav/estimators/tight_model.hpp"

namespace tagnav::estimators::tight {

/// Coefficients and geometry of the image law. A coefficient of 0 (or W / H of 0) removes
/// that surface.
struct ImageLaw {
  double width_m = 0.0;              ///< wall separation [m], >= 0 (0 = no walls)
  double height_m = 0.0;             ///< ceiling height above the road [m], >= 0 (0 = none)
  double wall_reflection = -0.5;     ///< amplitude reflection coefficient, [-1, 1]
  double floor_reflection = -0.5;    ///< [-1, 1]
  double ceiling_reflection = -0.5;  ///< [-1, 1]
  int max_order = 3;                 ///< reflections per axis, 0..6
  double frequency_hz = 0.0;         ///< carrier [Hz], > 0
  double r1 = -70.0;                 ///< free-space RSSI at 1 m (direct ray alone), dataset unit
  double units_per_db = 1.0;         ///< dataset RSSI units per dB (1 for dBm), > 0
  double min_distance_m = 0.1;       ///< distance floor of every ray [m]

  /// Throws tagnav::Error (field `image.<name>`) when a value is out of range.
  void validate() const;
};

/// One link in road coordinates: what the image sum needs beyond the 3-D distance.
struct ImageLink {
  double tag_offset_m = 0.0;      ///< tag lateral offset from the centreline (+ left) [m]
  double tag_height_m = 0.0;      ///< tag height above the road surface [m]
  double antenna_offset_m = 0.0;  ///< antenna lateral offset [m]
  double antenna_height_m = 0.0;  ///< antenna height above the road surface [m]
  /// Covariance of the antenna's horizontal position in road axes (along the antenna − tag
  /// separation, lateral offset) [m²]. Zero (the default): the coherent law. Otherwise the
  /// expected power over that Gaussian uncertainty with the path differences linearised,
  ///
  ///     E|F|² = Σ_ij a_i a_j ρ_ij cos(k (L_i − L_j)),  ρ_ij = exp(−½ k² v_ijᵀ Σ v_ij),
  ///
  /// a_i = g_i / L_i, v_ij = ∇L_i − ∇L_j (the rays' path gradients in road axes): fringes
  /// finer than the uncertainty average out (ρ → 0, the incoherent power sum), the ones the
  /// filter resolves stay (ρ → 1). The derivatives hold ρ fixed (it moves with the geometry
  /// far more slowly than the phases do).
  Eigen::Matrix2d position_covariance = Eigen::Matrix2d::Zero();
  /// With a position covariance: also the variance of the reading's coherent power about
  /// that expectation (ImageValue::fringe_variance).
  bool fringe_variance = false;
};

/// Value and derivatives of the image law for one link.
struct ImageValue {
  double h = 0.0;           ///< expected RSSI, dataset unit
  double dh_dd = 0.0;       ///< ∂h/∂(3-D distance), offsets held
  double dh_doffset = 0.0;  ///< ∂h/∂(antenna offset), 3-D distance held
  /// With ImageLink::fringe_variance: the variance of the coherent law's value (the reading's
  /// mean) about h over the position uncertainty, dataset unit². The fringes the averaging
  /// removes are still in every reading — at one position the rays add coherently — so a row
  /// predicted by their average is off by them: by up to ±10 dB near a null where the
  /// uncertainty spans fringes, by nothing where it does not. Split F into the part coherent
  /// with its strongest ray, S = |Σ_i ρ_i,ref b_i|², and the rest, D = E|F|² − S (≥ 0); the
  /// reading's power is then Rician-like with K = S / D, var(|F|²) = D (2S + D), and by the
  /// delta method var(h) = (10 u / ln 10)² D (2S + D) / (E|F|²)², capped at the Rayleigh
  /// value (5.57 dB)². 0 for the coherent law.
  double fringe_variance = 0.0;
};

/// h for a tag whose free-space RSSI at 1 m is `r1_tag` at 3-D distance `distance_m`.
/// The along-track separation is the one that gives the direct ray its 3-D length.
[[nodiscard]] ImageValue evaluate_image(const ImageLaw& law, double r1_tag, double distance_m,
                                        const ImageLink& link);

/// The road around a vehicle position, linearised: the centreline point and horizontal left
/// normal at the vehicle's station, so antenna offset = normal · (p_antenna − origin).
struct RoadFrame {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();   ///< centreline point, ENU [m]
  Eigen::Vector2d normal = Eigen::Vector2d::UnitY();  ///< unit left normal
};

/// One reading for the image law: the RSSI reading plus the tag's road coordinates and the
/// road frame under the vehicle.
struct ImageReading {
  RssiReading reading;
  double tag_offset_m = 0.0;
  double tag_height_m = 0.0;
  RoadFrame frame;
  /// Covariance of the state's (pe, pn, ψ) [m², m rad, rad²] for the fringe-averaged law
  /// (ImageLink::position_covariance); zero = the coherent law.
  Eigen::Matrix3d state_covariance = Eigen::Matrix3d::Zero();
  /// With a state covariance: the prediction's variance (ScalarPrediction::variance) is the
  /// fringes' (ImageValue::fringe_variance).
  bool fringe_variance = false;
};

/// h(x) of one reading with the image law and its Jacobian row (entries on pe, pn, ψ).
[[nodiscard]] ScalarPrediction predict_rssi_image(const State& x, const ImageReading& reading,
                                                  const ImageLaw& law);

}  // namespace tagnav::estimators::tight
