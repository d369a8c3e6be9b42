#pragma once
/// \file
/// RSSI -> distance models behind one interface (SPEC §2.1 ranging). All work in the RSSI
/// unit of the data they were calibrated on (dBm or Song's normalised 0..255).

#include <iosfwd>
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
};

/// Loads any model written by RangingModel::save. Throws tagnav::Error (file, line, field)
/// on malformed input. `source_name` names the stream in errors.
[[nodiscard]] std::unique_ptr<RangingModel> load_ranging_model(std::istream& in,
                                                               const std::string& source_name);
/// Convenience: opens and loads a file.
[[nodiscard]] std::unique_ptr<RangingModel> load_ranging_model_file(const std::string& path);

}  // namespace tagnav::ranging
