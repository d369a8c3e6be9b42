// load_ranging_model: the reader of every model written by RangingModel::save.
#include <cmath>
#include <fstream>
#include <istream>
#include <memory>
#include <string>

#include "model_text.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/lssvm_model.hpp"
#include "tagnav/ranging/path_loss_model.hpp"
#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::ranging {
namespace {

// Upper bound on kernel centres / σ bins in a file: rejects absurd counts before allocating.
constexpr std::size_t kMaxCentres = 10'000'000;
constexpr std::size_t kMaxSigmaBins = 100'000;

// Re-throws a parameter-validation error with the file name and the line just read.
template <class Make>
auto construct(detail::ModelReader& reader, Make&& make) {
  try {
    return make();
  } catch (const Error& e) {
    reader.fail(e.where().field, e.issues().front().message);
  }
}

std::unique_ptr<RangingModel> load_path_loss(detail::ModelReader& reader, bool free_space) {
  const double r1 = reader.number("r1");
  const double n = reader.number("n");
  if (free_space && n != 2.0) reader.fail("n", "a free-space model has n = 2");
  const double sigma_rssi = reader.number("sigma_rssi");
  DistanceLimits limits;
  limits.min_m = reader.number("min_distance");
  limits.max_m = reader.number("max_distance");
  reader.finish();
  return construct(reader, [&]() -> std::unique_ptr<RangingModel> {
    if (free_space) return std::make_unique<FreeSpaceModel>(r1, sigma_rssi, limits);
    return std::make_unique<LogDistanceModel>(r1, n, sigma_rssi, limits);
  });
}

std::unique_ptr<RangingModel> load_lssvm(detail::ModelReader& reader) {
  LssvmParameters p;
  p.kind = reader.value("kind");
  if (p.kind != "exact" && p.kind != "fixed-size") {
    reader.fail("kind", "expected 'exact' or 'fixed-size', found '" + p.kind + "'");
  }
  p.rssi_mean = reader.number("rssi_mean");
  p.rssi_scale = reader.number("rssi_scale");
  p.kernel_sigma = reader.number("kernel_sigma");
  p.gamma = reader.number("gamma");
  p.bias = reader.number("bias");
  p.rssi_min = reader.number("rssi_min");
  p.rssi_max = reader.number("rssi_max");
  p.limits.min_m = reader.number("min_distance");
  p.limits.max_m = reader.number("max_distance");
  const std::size_t centres = reader.count("centres", kMaxCentres);
  p.centres.reserve(centres);
  p.coefficients.reserve(centres);
  for (std::size_t i = 0; i < centres; ++i) {
    const auto parts = reader.next("centre");
    if (parts.size() != 2) reader.fail("centre", "expected 'centre coefficient'");
    p.centres.push_back(reader.parse_number(parts[0], "centre"));
    p.coefficients.push_back(reader.parse_number(parts[1], "coefficient"));
  }
  const std::size_t bins = reader.count("sigma_bins", kMaxSigmaBins);
  for (std::size_t i = 0; i < bins; ++i) {
    const auto parts = reader.next("sigma_bin");
    if (parts.size() != 2) reader.fail("sigma_bin", "expected 'upper_edge sigma'");
    const double edge = reader.parse_number_or_inf(parts[0], "sigma_bin");
    if (i + 1 < bins && !std::isfinite(edge))
      reader.fail("sigma_bin", "inner edges must be finite");
    if (i + 1 == bins && edge != HUGE_VAL) reader.fail("sigma_bin", "last edge must be inf");
    if (i + 1 < bins) p.sigma_edges.push_back(edge);
    p.sigma_values.push_back(reader.parse_number(parts[1], "sigma"));
  }
  reader.finish();
  return construct(reader, [&]() -> std::unique_ptr<RangingModel> {
    return std::make_unique<LssvmModel>(std::move(p));
  });
}

}  // namespace

std::unique_ptr<RangingModel> load_ranging_model(std::istream& in, const std::string& source_name) {
  detail::ModelReader reader(in, source_name);
  const auto header = reader.next("tagnav-ranging-model");
  if (header.size() != 2 || header[0] != "tagnav-ranging-model") {
    reader.fail("tagnav-ranging-model",
                "not a tagnav ranging model (first line must be "
                "'tagnav-ranging-model 1')");
  }
  if (header[1] != "1") {
    reader.fail("tagnav-ranging-model",
                "unsupported format version '" + header[1] + "' (1 expected)");
  }
  const std::string model = reader.value("model");
  if (model == "free-space") return load_path_loss(reader, true);
  if (model == "log-distance") return load_path_loss(reader, false);
  if (model == "lssvm") return load_lssvm(reader);
  reader.fail("model",
              "unknown model '" + model + "' (expected free-space, log-distance or lssvm)");
}

std::unique_ptr<RangingModel> load_ranging_model_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, 0, "", "cannot open ranging model file");
  return load_ranging_model(in, path);
}

}  // namespace tagnav::ranging
