#pragma once
/// \file
/// Fitting the RSSI law of `tight` (docs/methods/tight.md, "Fitting the image law"): from a
/// survey (readings paired with a reference trajectory: `tagnav calibrate --survey`, or the
/// benchmark's site survey) and in the M step of the self-calibration (readings paired with
/// a smoothed track, no ground truth). The fits are pure functions of the pairs, so they are
/// testable on their own.

#include <yaml-cpp/node/node.h>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/estimators/tight_model.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/records.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators::tight {

/// One reading with the link geometry of the track it is paired with.
struct CalibrationPair {
  double rssi = 0.0;        ///< measured, dataset unit
  double r1_offset = 0.0;   ///< the tag's own r1 minus the law's (0 without tags.csv r1)
  double distance_m = 0.0;  ///< tag – antenna 3-D distance [m]
  ImageLink link;           ///< road coordinates of both ends (image law only)
};

/// What a fit found.
struct CalibrationFit {
  bool ok = false;
  std::size_t used = 0;  ///< pairs kept after trimming
  double sigma = 0.0;    ///< RMS residual of the kept pairs, dataset unit
};

/// Fewest pairs a fit accepts (below, the law is not refitted).
inline constexpr std::size_t kMinCalibrationPairs = 50;

/// Log-distance law h = r1 − 10 n log10 d by least squares, then once more without the
/// residuals beyond 3σ. Leaves `law` untouched unless ok (n > 0 and enough pairs).
CalibrationFit fit_log_distance(const std::vector<CalibrationPair>& pairs, RssiLaw& law);

/// Image law: r1 and the three reflection coefficients (geometry and carrier held) by a
/// coarse grid over the coefficients with r1 in closed form (scored on ≤ 600 of the pairs),
/// then Gauss–Newton with Huber
/// weights (k = 1.5σ) on all four; coefficients kept in [−0.95, 0.95]. At most
/// `max_pairs` pairs are used (evenly spaced through the list). Leaves `law` untouched
/// unless ok.
CalibrationFit fit_image(const std::vector<CalibrationPair>& pairs, ImageLaw& law,
                         std::size_t max_pairs = 3000);

/// One pose of a reference (or smoothed) trajectory: the vehicle centre.
struct TrackPose {
  double t = 0.0;                                      ///< [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< ENU [m]
  double yaw = 0.0;                                    ///< [rad] (docs/conventions.md)
};

/// Where the readings of a pairing went (they sum to `readings`).
struct PairingCounts {
  std::size_t readings = 0;
  std::size_t paired = 0;
  std::size_t outside_track = 0;    ///< before the first / after the last pose
  std::size_t unknown_tag = 0;      ///< tag id not in tags.csv
  std::size_t unknown_antenna = 0;  ///< antenna index beyond the dataset's lever arms
  std::size_t beyond_range = 0;     ///< tag–antenna distance > max_range_m
};

/// The link geometry of one pairing: what the track does not say.
struct PairingSite {
  const site::TagDatabase* tags = nullptr;                 ///< required
  const std::vector<Eigen::Vector3d>* antennas = nullptr;  ///< lever arms; null/empty = centre
  const geo::Road* road = nullptr;                         ///< gives the image law's link geometry
  double max_range_m = 30.0;                               ///< farther links are left out [m]
  double law_r1 = 0.0;  ///< r1 the pairs' r1_offset refers to (a tag's tags.csv r1 minus it)
  double min_distance_m = 0.1;  ///< distance floor [m]
};

/// Each reading (any order) paired with the antenna position of `track` (sorted by t,
/// strictly increasing; position and yaw
/// interpolated linearly at the reading's time), the antenna at p + R_z(ψ) lever arm, the
/// vehicle centre on the road surface. `counts` (optional) receives where the readings went.
[[nodiscard]] std::vector<CalibrationPair> pair_with_track(
    const std::vector<io::RfidRecord>& readings, const std::vector<TrackPose>& track,
    const PairingSite& site, PairingCounts* counts = nullptr);

/// Which law a survey fit writes.
enum class SurveyLawKind {
  kLogDistance,  ///< h = r1 − 10 n log10 d
  kImage,        ///< the image law (tight_image.hpp)
  kAuto,         ///< the image law where it explains the survey clearly better (below)
};

/// Options of fit_survey_law.
struct SurveyLawOptions {
  SurveyLawKind kind = SurveyLawKind::kAuto;
  /// The image law's carrier, geometry and order (coefficients and r1 are fitted); needed
  /// for kImage, and for kAuto to consider the image law at all.
  std::optional<ImageLaw> image;
  /// kAuto picks the image law when its residual RMS is below (1 − auto_min_gain) × the
  /// log-distance law's: one extra (four instead of two) parameters must pay for itself on
  /// the survey, not only fit its noise. In [0, 1).
  double auto_min_gain = 0.1;
  void validate() const;  ///< throws tagnav::Error (field `image`, `auto_min_gain`)
};

/// Residuals of a fitted law on its pairs (dataset RSSI unit).
struct LawResiduals {
  std::size_t count = 0;
  double mean = 0.0;
  double std = 0.0;  ///< population standard deviation
  double rms = 0.0;
  double mad_sigma = 0.0;  ///< 1.4826 × median |e − median e| (robust σ)
  double max_abs = 0.0;
};

/// What fit_survey_law found: both laws where fitted, and the one chosen.
struct SurveyLaw {
  std::size_t pairs = 0;
  RssiLaw distance;  ///< the log-distance fit (always attempted)
  CalibrationFit distance_fit;
  LawResiduals distance_residuals;
  std::optional<ImageLaw> image;  ///< set when the image law was fitted
  CalibrationFit image_fit;
  LawResiduals image_residuals;
  bool image_chosen = false;
  std::string reason;         ///< one line: why this law
  double units_per_db = 1.0;  ///< the pairs' RSSI units per dB (options.image's; else 1)
};

/// Fits the log-distance law and (options.image) the image law to `pairs` and chooses one.
/// Throws tagnav::Error (field `pairs`) when fewer than kMinCalibrationPairs pairs are given
/// or the chosen law cannot be fitted.
[[nodiscard]] SurveyLaw fit_survey_law(const std::vector<CalibrationPair>& pairs,
                                       const SurveyLawOptions& options);

/// Residuals of the log-distance law / the image law on `pairs`.
[[nodiscard]] LawResiduals law_residuals(const std::vector<CalibrationPair>& pairs,
                                         const RssiLaw& law);
[[nodiscard]] LawResiduals law_residuals(const std::vector<CalibrationPair>& pairs,
                                         const ImageLaw& law);

/// The tight config block of the chosen law (`--config` of `locate --method tight`):
/// `ranging: {r1, exponent}` for the log-distance law; `ranging: {r1, exponent: 2u}` (the
/// image law's direct ray, u = units_per_db) and `image: {...}`
/// for the image law, plus the start / lock / IMU options docs/methods/tight.md recommends
/// for it; `rssi_sigma` = the chosen law's robust residual σ (mad_sigma), at least 1 dB
/// (units_per_db units).
[[nodiscard]] YAML::Node survey_law_config(const SurveyLaw& law);

}  // namespace tagnav::estimators::tight
