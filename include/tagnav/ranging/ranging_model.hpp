#pragma once
/// \file
/// RSSI -> distance models behind one interface (SPEC §2.1 ranging). All work in the RSSI
/// unit of the data they were calibrated on (dBm or Song's normalised 0..255).

#include <iosfwd>
#include <limits>
#include <memory>
#include <string>

namespace tagnav::ranging {

/// An RSSI -> distance model. Implementations are immutable and thread-safe to query.
class RangingModel {
 public:
  virtual ~RangingModel() = default;

  /// Model name as used on the CLI and in model files ("free-space", "log-distance", "lssvm").
  [[nodiscard]] virtual std::string name() const = 0;
  /// Estimated distance [m] for one RSSI reading; always finite and > 0.
  [[nodiscard]] virtual double distance(double rssi) const = 0;
  /// 1-sigma uncertainty [m] of distance(rssi); estimators may use it as range noise.
  [[nodiscard]] virtual double sigma_distance(double rssi) const = 0;
  /// Writes the model as a self-describing text file (first line "tagnav-ranging-model 1").
  virtual void save(std::ostream& out) const = 0;
  /// The RSSI the model expects at `distance_m` [m] (its inverse), used for RSSI-domain
  /// residuals (S Table 1 "RSS fitting errors"). NaN when a model has no inverse.
  [[nodiscard]] virtual double expected_rssi(double distance_m) const {
    static_cast<void>(distance_m);
    return std::numeric_limits<double>::quiet_NaN();
  }
  /// True when `rssi` lies inside the RSSI range the model was calibrated on; outside it a
  /// data-driven model clamps (docs/methods/ranging.md) and estimators may choose to gate.
  [[nodiscard]] virtual bool in_calibrated_range(double rssi) const {
    static_cast<void>(rssi);
    return true;
  }
};

/// Loads any model written by RangingModel::save. Throws tagnav::Error (file, line, field)
/// on malformed input. `source_name` names the stream in errors.
[[nodiscard]] std::unique_ptr<RangingModel> load_ranging_model(std::istream& in,
                                                               const std::string& source_name);
/// Convenience: opens and loads a file.
[[nodiscard]] std::unique_ptr<RangingModel> load_ranging_model_file(const std::string& path);

}  // namespace tagnav::ranging
