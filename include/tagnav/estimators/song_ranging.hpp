#pragma once
/// \file
/// Ranges for the Song methods: RSSI -> range conversion (a ranging model, or the
/// log-distance law with per-tag r1) and ranging-radio distances (ranges.csv), each turned
/// into a song::RangeObservation with the tag position and the antenna lever arm.

#include <optional>

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/song_measurements.hpp"

namespace tagnav::estimators::song {

/// RSSI -> range conversion settings. The context's ranging model is used when present;
/// otherwise the log-distance law d = 10^((r1 − rssi)/(10 n)) with the tag's own r1 when
/// tags.csv gives one, else `r1` below. Also the limits and default σ of ranges.csv.
struct RangingOptions {
  /// RSSI at 1 m in the dataset's RSSI unit; unset = −70 dBm (T Table V) on dBm datasets.
  /// Other units (S's normalised 0–255) have no such default: a ranging model, this value,
  /// or a per-tag r1 in tags.csv is required, else construction fails with an Error.
  std::optional<double> r1;
  double exponent = 2.0;          ///< path-loss exponent n > 0
  bool sigma_from_model = false;  ///< true: R from the ranging model's sigma_distance()
  double range_sigma_m = 1.0;     ///< constant range 1σ (S uses one constant R) [m]
  double min_range_m = 0.05;      ///< RSSI ranges below are rejected ("range out of limits") [m]
  double max_range_m = 30.0;      ///< RSSI ranges above are rejected [m]
  /// ranges.csv (a ranging radio): 1σ [m] of a range whose row states none (sigma 0).
  double radio_sigma_m = 0.3;
  /// ranges.csv: distances above this are rejected ("range out of limits") [m]. Radio
  /// ranges have no lower limit (a UWB range of 0.2 m is a measurement, not an RSSI
  /// artefact).
  double radio_max_range_m = 200.0;
  /// Throws tagnav::Error naming the field (ranging.*).
  void validate() const;
};

/// Converts the readings the event pipeline resolved (tag, lever arm) into ranges.
class RangeConverter {
 public:
  RangeConverter(const EstimatorContext& context, const RangingOptions& options);

  /// Throws tagnav::Error when RSSI cannot become a range (no ranging model, no r1 option, a
  /// dataset not in dBm and tags without their own r1). `only_for_start`: the method ranges
  /// only for its first fix (dr), so the message also offers a configured initial state.
  void require_rssi_conversion(bool only_for_start) const;

  /// The range of an RFID reading; nullopt with `rejection` set (a reason of
  /// estimators::reasons) when it is outside the limits.
  [[nodiscard]] std::optional<RangeObservation> from_rssi(const TagReading& reading,
                                                          const char*& rejection) const;
  /// The range of a ranging-radio record (ranges.csv): its own σ, else radio_sigma_m.
  [[nodiscard]] std::optional<RangeObservation> from_radio(const RadioRangeReading& reading,
                                                           const char*& rejection) const;

 private:
  EstimatorContext context_;
  RangingOptions options_;
  double default_r1_ = 0.0;  ///< r1 for tags without their own (RangingOptions::r1 resolved)
};

}  // namespace tagnav::estimators::song
