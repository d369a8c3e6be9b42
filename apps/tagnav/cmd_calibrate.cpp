// tagnav calibrate SAMPLES.csv --model free-space|log-distance|lssvm -o MODEL.txt: fits a
// ranging model (docs/methods/ranging.md), prints its error statistics on the training
// samples, k-fold cross-validated and optionally on an independent --test file.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::cli {
namespace {

struct CalibrateOptions {
  std::string samples;
  std::string model = "lssvm";
  std::string output;
  std::string test;
  std::string curve;
  bool json = false;
  int folds = 5;
  std::uint64_t seed = ranging::CrossValidationOptions{}.seed;
  std::size_t prototypes = 0;  // 0 = exact LS-SVM unless the sample count needs fixed-size
  std::size_t exact_max = ranging::LssvmOptions{}.max_exact_samples;
  std::optional<double> r1;
};

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream out;
  out << std::setprecision(6) << v;
  return out.str();
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
      out += buffer;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string json_stats(const ranging::ErrorStats& s) {
  return "{\"count\": " + std::to_string(s.count) + ", \"mean\": " + number(s.mean) +
         ", \"std\": " + number(s.std) + ", \"rms\": " + number(s.rms) +
         ", \"max_abs\": " + number(s.max_abs) + "}";
}

std::string json_fit(const ranging::FitStatistics& s) {
  return "{\"distance_error_m\": " + json_stats(s.distance_error) +
         ", \"rssi_residual\": " + json_stats(s.rssi_residual) + "}";
}

void print_stats(const std::string& title, const ranging::FitStatistics& s) {
  auto row = [](const char* what, const ranging::ErrorStats& e) {
    std::printf("  %-22s n %6zu  mean %9.4f  std %9.4f  rms %9.4f  max|e| %9.4f\n", what, e.count,
                e.mean, e.std, e.rms, e.max_abs);
  };
  std::printf("%s\n", title.c_str());
  row("distance error [m]", s.distance_error);
  if (s.rssi_residual.count > 0) row("RSSI residual", s.rssi_residual);
}

void write_curve(const ranging::RangingModel& model, const ranging::SampleSet& set,
                 const std::string& path) {
  double lo = set.samples.front().rssi, hi = lo;
  for (const auto& s : set.samples) {
    lo = std::min(lo, s.rssi);
    hi = std::max(hi, s.rssi);
  }
  // 10 % beyond each end of the calibrated range, so a plot shows the clamping too.
  const double margin = 0.1 * (hi - lo);
  std::ofstream out(path);
  if (!out) throw Error(path, 0, "--curve", "cannot write the curve file");
  out << "# tagnav calibrate: " << model.name() << " fitted to " << set.source << "\n"
      << "rssi,distance,sigma,in_range\n";
  constexpr int kCurvePoints = 400;
  for (int i = 0; i <= kCurvePoints; ++i) {
    const double r = lo - margin + (hi - lo + 2.0 * margin) * i / kCurvePoints;
    char row[128];
    std::snprintf(row, sizeof row, "%.6g,%.6g,%.6g,%d\n", r, model.distance(r),
                  model.sigma_distance(r), model.in_calibrated_range(r) ? 1 : 0);
    out << row;
  }
  if (!out) throw Error(path, 0, "--curve", "error while writing the curve file");
}

void run_calibrate(const CalibrateOptions& o) {
  const ranging::SampleSet set = ranging::read_samples_file(o.samples);
  ranging::ModelKind kind = ranging::parse_model_kind(o.model);
  ranging::CalibrationOptions options;
  options.free_space.r1 = o.r1;
  options.lssvm.max_exact_samples = o.exact_max;
  if (kind == ranging::ModelKind::kLssvm &&
      (o.prototypes > 0 || set.samples.size() > options.lssvm.max_exact_samples)) {
    kind = ranging::ModelKind::kLssvmFixedSize;  // exact O(N³) solve too large, or asked for
    // Said where a user looks, not only in the JSON: the model differs from the one asked for.
    std::cerr << "tagnav: calibrate: using the fixed-size (Nystrom) LS-SVM: "
              << (o.prototypes > 0
                      ? "--prototypes given"
                      : std::to_string(set.samples.size()) + " samples exceed --exact-max " +
                            std::to_string(o.exact_max))
              << '\n';
  }
  if (o.prototypes > 0) options.fixed_size.prototypes = o.prototypes;
  options.validate();

  const auto fit = ranging::fit_model(kind, set, options);
  const ranging::FitStatistics training = ranging::evaluate(*fit.model, set.samples);
  std::optional<ranging::FitStatistics> cv;
  if (o.folds > 0) {
    ranging::CrossValidationOptions cv_options;
    cv_options.folds = o.folds;
    cv_options.seed = o.seed;
    cv = ranging::cross_validate(kind, set, options, cv_options);
  }
  std::optional<ranging::FitStatistics> test;
  std::string test_source;
  if (!o.test.empty()) {
    const ranging::SampleSet test_set = ranging::read_samples_file(o.test);
    test = ranging::evaluate(*fit.model, test_set.samples);
    test_source = test_set.source;
  }
  {
    std::ofstream out(o.output);
    if (!out) throw Error(o.output, 0, "-o", "cannot write the model file");
    fit.model->save(out);
    if (!out) throw Error(o.output, 0, "-o", "error while writing the model file");
  }
  if (!o.curve.empty()) write_curve(*fit.model, set, o.curve);

  const auto& s = fit.summary;
  const bool is_lssvm =
      kind == ranging::ModelKind::kLssvm || kind == ranging::ModelKind::kLssvmFixedSize;
  if (o.json) {
    std::cout << "{\"model\": " << json_string(fit.model->name())
              << ", \"kind\": " << json_string(ranging::to_string(kind))
              << ", \"samples_file\": " << json_string(set.source) << ", \"samples\": " << s.samples
              << ", \"model_file\": " << json_string(o.output);
    if (is_lssvm) {
      std::cout << ", \"gamma\": " << number(s.gamma) << ", \"kernel_sigma\": " << number(s.sigma)
                << ", \"search_loo_rmse_m\": " << number(s.search_loo_rmse)
                << ", \"search_samples\": " << s.search_samples
                << ", \"search_evaluations\": " << s.search_evaluations
                << ", \"kernel_centres\": " << s.prototypes;
    }
    std::cout << ", \"training\": " << json_fit(training);
    std::cout << ", \"cross_validation\": ";
    if (cv) {
      std::cout << "{\"folds\": " << o.folds << ", \"seed\": " << o.seed
                << ", \"statistics\": " << json_fit(*cv) << "}";
    } else {
      std::cout << "null";
    }
    std::cout << ", \"test\": ";
    if (test) {
      std::cout << "{\"file\": " << json_string(test_source)
                << ", \"statistics\": " << json_fit(*test) << "}";
    } else {
      std::cout << "null";
    }
    std::cout << "}\n";
    return;
  }
  std::printf("model %s (%s) fitted to %zu samples of %s\n", fit.model->name().c_str(),
              ranging::to_string(kind).c_str(), s.samples, set.source.c_str());
  if (is_lssvm) {
    std::printf(
        "  gamma %.6g, kernel sigma %.6g (standardised RSSI); LOO RMSE %.4f m on %zu search "
        "samples, %d candidates; %zu kernel centres\n",
        s.gamma, s.sigma, s.search_loo_rmse, s.search_samples, s.search_evaluations, s.prototypes);
  }
  print_stats("training samples:", training);
  if (cv) {
    print_stats(
        std::to_string(o.folds) + "-fold cross-validation (seed " + std::to_string(o.seed) + "):",
        *cv);
  }
  if (test) print_stats("test samples (" + test_source + "):", *test);
  std::printf("wrote %s%s%s\n", o.output.c_str(), o.curve.empty() ? "" : ", ", o.curve.c_str());
}

}  // namespace

void add_calibrate_command(CLI::App& app, GlobalOptions& global) {
  static_cast<void>(global);
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Fit a ranging model (RSSI -> distance) to distance,rssi[,tag_id] samples and report its "
      "errors: on the training samples, k-fold cross-validated, and on --test samples");
  cmd->add_option("SAMPLES", options->samples, "Calibration samples CSV (distance,rssi[,tag_id])")
      ->required();
  cmd->add_option("--model", options->model,
                  "free-space (T eq. 1), log-distance, lssvm (S eq. 1-9) or lssvm-fixed-size")
      ->check(CLI::IsMember({"free-space", "log-distance", "lssvm", "lssvm-fixed-size"}))
      ->capture_default_str();
  cmd->add_option("-o,--output", options->output, "Model file to write")->required();
  cmd->add_option("--test", options->test, "Independent samples CSV to evaluate the model on");
  cmd->add_option("--curve", options->curve,
                  "Write the fitted curve as CSV (rssi,distance,sigma,in_range)");
  cmd->add_flag("--json", options->json, "Print all statistics as JSON");
  cmd->add_option("--folds", options->folds, "Cross-validation folds (0 = none)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Cross-validation shuffling seed")
      ->capture_default_str();
  cmd->add_option("--prototypes", options->prototypes,
                  "LS-SVM: use the fixed-size (Nystrom) model with this many prototypes")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--exact-max", options->exact_max,
                  "lssvm: largest sample count fitted by the exact O(N^3) LS-SVM; above it the "
                  "fixed-size (Nystrom) model is used and said so on stderr")
      ->check(CLI::Range(std::size_t{3}, std::size_t{100000}))
      ->capture_default_str();
  cmd->add_option("--r1", options->r1, "free-space: fixed RSSI at 1 m instead of fitting it");
  cmd->callback([options] {
    if (options->folds == 1) throw Error("", 0, "--folds", "must be 0 (none) or >= 2");
    run_calibrate(*options);
  });
}

}  // namespace tagnav::cli
