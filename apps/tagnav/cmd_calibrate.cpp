// tagnav calibrate SAMPLES.csv --model free-space|log-distance|lssvm -o MODEL.txt: fits a
// ranging model (docs/methods/ranging.md), prints its error statistics on the training
// samples, k-fold cross-validated and optionally on an independent --test file.
// tagnav calibrate --survey DIR --model auto|image|log-distance -o LAW.yaml: fits the RSSI
// law of `tight` to a survey drive (a dataset with groundtruth.csv) and writes the config
// block tight takes (docs/methods/tight.md, "Fitting the image law").

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "commands.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::cli {
namespace {

struct CalibrateOptions {
  std::string samples;
  std::string survey;
  std::string model;  // "" = lssvm for SAMPLES, auto for --survey
  std::string output;
  std::string test;
  std::string curve;
  bool json = false;
  int folds = 5;
  std::uint64_t seed = ranging::CrossValidationOptions{}.seed;
  std::size_t prototypes = 0;  // 0 = exact LS-SVM unless the sample count needs fixed-size
  std::size_t exact_max = ranging::LssvmOptions{}.max_exact_samples;
  std::optional<double> r1;
  // --survey only
  std::optional<double> frequency_mhz;
  std::optional<double> units_per_db;
  std::optional<double> width_m;
  std::optional<double> height_m;
  int max_order = estimators::tight::ImageLaw{}.max_order;
  double max_range_m = estimators::tight::PairingSite{}.max_range_m;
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

std::string json_residuals(const estimators::tight::LawResiduals& r) {
  return "{\"count\": " + std::to_string(r.count) + ", \"mean\": " + number(r.mean) +
         ", \"std\": " + number(r.std) + ", \"rms\": " + number(r.rms) +
         ", \"mad_sigma\": " + number(r.mad_sigma) + ", \"max_abs\": " + number(r.max_abs) + "}";
}

void print_residuals(const char* what, const estimators::tight::LawResiduals& r) {
  std::printf(
      "  %-26s n %6zu  mean %8.3f  std %8.3f  rms %8.3f  robust sigma %8.3f  max|e| %8.3f\n", what,
      r.count, r.mean, r.std, r.rms, r.mad_sigma, r.max_abs);
}

// --survey: tight's RSSI law from readings paired with the survey's reference trajectory.
void run_survey(const CalibrateOptions& o) {
  namespace tight = estimators::tight;
  const io::Dataset dataset = io::read_dataset(o.survey);
  const std::string dir = o.survey + "/";
  if (dataset.groundtruth.size() < 2) {
    throw Error(dir + "groundtruth.csv", 0, "groundtruth",
                "a survey needs its reference trajectory (groundtruth.csv with at least 2 rows): "
                "the law is fitted to readings at known positions");
  }
  if (dataset.rfid.empty()) {
    throw Error(dir + "rfid.csv", 0, "rfid", "a survey needs RSSI readings (rfid.csv has none)");
  }
  std::optional<geo::Road> road;
  if (dataset.meta.road) road.emplace(*dataset.meta.road);

  const std::string kind_name = o.model.empty() ? "auto" : o.model;
  tight::SurveyLawOptions law_options;
  law_options.kind = kind_name == "image"          ? tight::SurveyLawKind::kImage
                     : kind_name == "log-distance" ? tight::SurveyLawKind::kLogDistance
                                                   : tight::SurveyLawKind::kAuto;
  const bool dbm = dataset.meta.rssi_unit == io::RssiUnit::kDbm;
  if (law_options.kind != tight::SurveyLawKind::kLogDistance) {
    const bool need = law_options.kind == tight::SurveyLawKind::kImage;
    if (!road && need) {
      throw Error(dir + "dataset.yaml", 0, "road",
                  "--model image needs the road: the image law takes the tunnel cross-section "
                  "(width, height_m) from it");
    }
    if (!o.frequency_mhz && need) {
      throw Error("", 0, "--frequency-mhz",
                  "--model image needs the reader's carrier frequency (e.g. 312 for T Table IV)");
    }
    if (!dbm && !o.units_per_db && need) {
      throw Error("", 0, "--units-per-db",
                  "the survey's RSSI is not in dBm: give its units per dB for the image law");
    }
    if (road && o.frequency_mhz && (dbm || o.units_per_db)) {
      tight::ImageLaw image;
      image.frequency_hz = *o.frequency_mhz * 1e6;
      image.width_m = o.width_m.value_or(road->width_m());
      image.height_m = o.height_m.value_or(road->spec().height_m);
      image.max_order = o.max_order;
      image.units_per_db = o.units_per_db.value_or(1.0);
      law_options.image = image;
    }
  }
  tight::PairingSite site;
  site.tags = &dataset.tags;
  site.antennas = &dataset.meta.antennas;
  site.road = road ? &*road : nullptr;
  site.max_range_m = o.max_range_m;
  std::vector<tight::TrackPose> track;
  track.reserve(dataset.groundtruth.size());
  for (const auto& row : dataset.groundtruth) track.push_back({row.t, row.position, row.yaw});
  tight::PairingCounts counts;
  const std::vector<tight::CalibrationPair> pairs =
      tight::pair_with_track(dataset.rfid, track, site, &counts);
  if (pairs.size() < tight::kMinCalibrationPairs) {
    throw Error(dir + "rfid.csv", 0, "rfid",
                std::to_string(pairs.size()) + " of " + std::to_string(counts.readings) +
                    " readings pair with the reference trajectory within " + number(o.max_range_m) +
                    " m (outside its time span " + std::to_string(counts.outside_track) +
                    ", unknown tag " + std::to_string(counts.unknown_tag) + ", unknown antenna " +
                    std::to_string(counts.unknown_antenna) + ", beyond range " +
                    std::to_string(counts.beyond_range) + "); a fit needs at least " +
                    std::to_string(tight::kMinCalibrationPairs));
  }
  const tight::SurveyLaw law = tight::fit_survey_law(pairs, law_options);
  const YAML::Node config = tight::survey_law_config(law);
  {
    std::ofstream out(o.output);
    if (!out) throw Error(o.output, 0, "-o", "cannot write the law file");
    out << "# tagnav calibrate --survey " << o.survey << ": tight's RSSI law (" << law.reason
        << ")\n# fitted to " << pairs.size() << " readings; use: tagnav locate DIR --method "
        << "tight --config " << o.output << "\n";
    YAML::Emitter emitter;
    emitter.SetDoublePrecision(6);  // far below the fits' uncertainty
    emitter << config;
    out << emitter.c_str() << "\n";
    if (!out) throw Error(o.output, 0, "-o", "error while writing the law file");
  }
  const char* chosen = law.image_chosen ? "image" : "log-distance";
  if (o.json) {
    std::cout << "{\"survey\": " << json_string(o.survey) << ", \"law\": " << json_string(chosen)
              << ", \"reason\": " << json_string(law.reason)
              << ", \"output\": " << json_string(o.output) << ", \"readings\": " << counts.readings
              << ", \"pairs\": " << pairs.size()
              << ", \"left_out\": {\"outside_track\": " << counts.outside_track
              << ", \"unknown_tag\": " << counts.unknown_tag
              << ", \"unknown_antenna\": " << counts.unknown_antenna
              << ", \"beyond_range\": " << counts.beyond_range << "}, \"log_distance\": ";
    if (law.distance_fit.ok) {
      std::cout << "{\"r1\": " << number(law.distance.r1)
                << ", \"exponent\": " << number(law.distance.exponent)
                << ", \"residuals\": " << json_residuals(law.distance_residuals) << "}";
    } else {
      std::cout << "null";
    }
    std::cout << ", \"image\": ";
    if (law.image) {
      const tight::ImageLaw& l = *law.image;
      std::cout << "{\"r1\": " << number(l.r1)
                << ", \"wall_reflection\": " << number(l.wall_reflection)
                << ", \"floor_reflection\": " << number(l.floor_reflection)
                << ", \"ceiling_reflection\": " << number(l.ceiling_reflection)
                << ", \"frequency_mhz\": " << number(l.frequency_hz / 1e6)
                << ", \"width_m\": " << number(l.width_m)
                << ", \"height_m\": " << number(l.height_m)
                << ", \"residuals\": " << json_residuals(law.image_residuals) << "}";
    } else {
      std::cout << "null";
    }
    std::cout << "}\n";
    return;
  }
  std::printf(
      "tight RSSI law fitted to %zu of %zu readings of %s (left out: %zu outside the "
      "trajectory, %zu unknown tag, %zu unknown antenna, %zu beyond %.1f m)\n",
      pairs.size(), counts.readings, o.survey.c_str(), counts.outside_track, counts.unknown_tag,
      counts.unknown_antenna, counts.beyond_range, o.max_range_m);
  if (law.distance_fit.ok) {
    std::printf("log-distance law: r1 %.4g, exponent %.4g\n", law.distance.r1,
                law.distance.exponent);
    print_residuals("residual (RSSI unit)", law.distance_residuals);
  }
  if (law.image) {
    const tight::ImageLaw& l = *law.image;
    std::printf(
        "image law: r1 %.4g, wall %.3f, floor %.3f, ceiling %.3f (%.6g MHz, %.3g x %.3g m, "
        "order %d)\n",
        l.r1, l.wall_reflection, l.floor_reflection, l.ceiling_reflection, l.frequency_hz / 1e6,
        l.width_m, l.height_m, l.max_order);
    print_residuals("residual (RSSI unit)", law.image_residuals);
  }
  std::printf("chosen: %s\nwrote %s\n", law.reason.c_str(), o.output.c_str());
}

void run_calibrate(const CalibrateOptions& o) {
  if (!o.survey.empty()) {
    run_survey(o);
    return;
  }
  const ranging::SampleSet set = ranging::read_samples_file(o.samples);
  ranging::ModelKind kind = ranging::parse_model_kind(o.model.empty() ? "lssvm" : o.model);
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
      "errors: on the training samples, k-fold cross-validated, and on --test samples. With "
      "--survey DIR instead: fit tight's RSSI law (image or log-distance) to a survey drive with "
      "a reference trajectory and write the config block `locate --method tight --config` takes");
  cmd->add_option("SAMPLES", options->samples, "Calibration samples CSV (distance,rssi[,tag_id])");
  cmd->add_option("--survey", options->survey,
                  "Survey dataset directory (rfid.csv + groundtruth.csv): fit tight's RSSI law "
                  "to its readings at the reference positions instead of a ranging model");
  cmd->add_option("--model", options->model,
                  "SAMPLES: free-space (T eq. 1), log-distance, lssvm (S eq. 1-9; the default) or "
                  "lssvm-fixed-size; --survey: auto (the default: the image law where its "
                  "residual RMS is >= 10 % below the log-distance law's), image or log-distance")
      ->check(CLI::IsMember(
          {"free-space", "log-distance", "lssvm", "lssvm-fixed-size", "image", "auto"}));
  cmd->add_option("-o,--output", options->output,
                  "Model file to write (--survey: the tight config YAML)")
      ->required();
  cmd->add_option("--frequency-mhz", options->frequency_mhz,
                  "--survey: the reader's carrier [MHz] (needed for the image law)")
      ->check(CLI::Range(1.0, 1e5));
  cmd->add_option("--units-per-db", options->units_per_db,
                  "--survey: RSSI units per dB when the survey is not in dBm (image law)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--width", options->width_m,
                  "--survey: tunnel wall separation [m] (default: the road's width)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--height", options->height_m,
                  "--survey: tunnel ceiling height [m] (default: the road's height_m)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-order", options->max_order, "--survey: image reflections per axis")
      ->check(CLI::Range(0, 6))
      ->capture_default_str();
  cmd->add_option("--max-range", options->max_range_m,
                  "--survey: readings of farther links are left out [m]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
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
    if (options->samples.empty() == options->survey.empty()) {
      throw Error("", 0, "SAMPLES", "give either a samples CSV or --survey DIR (not both)");
    }
    const bool survey_model = options->model.empty() || options->model == "auto" ||
                              options->model == "image" || options->model == "log-distance";
    if (!options->survey.empty() && !survey_model) {
      throw Error("", 0, "--model", "--survey fits tight's law: auto, image or log-distance");
    }
    if (options->survey.empty() && (options->model == "auto" || options->model == "image")) {
      throw Error("", 0, "--model", "'" + options->model + "' needs --survey DIR");
    }
    run_calibrate(*options);
  });
}

}  // namespace tagnav::cli
