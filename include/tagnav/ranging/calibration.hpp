#pragma once
/// \file
/// Calibration of ranging models from (distance, RSSI) samples: sample files, fitting per
/// model with Options, error statistics, k-fold cross-validation and the two-model
/// comparison of S Table 1. docs/methods/ranging.md.

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/io/records.hpp"
#include "tagnav/ranging/lssvm_model.hpp"
#include "tagnav/ranging/lssvm_solver.hpp"
#include "tagnav/ranging/path_loss_model.hpp"
#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::ranging {

/// One calibration sample: the RSSI received at a known distance.
struct Sample {
  double distance = 0.0;            ///< true antenna–tag distance [m], (0, kMaxSampleDistance_m]
  double rssi = 0.0;                ///< received signal strength (RSSI unit of the file)
  std::optional<io::TagId> tag_id;  ///< transmitting tag, when known
  std::size_t line = 0;             ///< 1-based line in the source file (0 = not from a file)
};

/// Largest calibration distance accepted [m]: no RFID link of either paper reaches 100 m
/// (T: 40 m range, S: 9 m); 1000 m leaves room for any active tag while a value in
/// millimetres or a swapped column is still refused.
inline constexpr double kMaxSampleDistance_m = 1000.0;

/// A sample set and where it came from (named in errors).
struct SampleSet {
  std::string source;  ///< file name or description
  std::vector<Sample> samples;
};

/// Reads `distance,rssi[,tag_id]` CSV: a header row naming the columns (any order, extra
/// columns rejected), `#` comment lines and blank lines ignored, a UTF-8 byte order mark
/// skipped, numbers with an optional leading '+'. Throws tagnav::Error with file, line and
/// field on a malformed row, a non-finite or out-of-range number, a distance outside
/// (0, kMaxSampleDistance_m], fewer than 3 samples, every sample at the same RSSI or at the
/// same distance.
[[nodiscard]] SampleSet read_samples_csv(std::istream& in, const std::string& source_name);
/// Convenience: opens and reads a file (throws tagnav::Error if it cannot be opened).
[[nodiscard]] SampleSet read_samples_file(const std::string& path);
/// Writes samples in the format read_samples_csv reads (round-trip precision).
void write_samples_csv(std::ostream& out, const std::vector<Sample>& samples);

/// The checks read_samples_csv applies, for samples built in code (e.g. by the simulator):
/// finite values, 0 < distance ≤ kMaxSampleDistance_m, at least 3 samples, not all RSSI
/// equal, not all distances equal. Throws tagnav::Error.
void validate_samples(const SampleSet& set);

/// Summary of a list of errors.
struct ErrorStats {
  std::size_t count = 0;
  double mean = 0.0;     ///< signed mean
  double std = 0.0;      ///< population standard deviation (rms² = mean² + std²)
  double rms = 0.0;      ///< root mean square
  double max_abs = 0.0;  ///< largest |error|
};
[[nodiscard]] ErrorStats error_stats(const std::vector<double>& errors);

/// Errors of a model on samples: distance error = distance(rssi) − true distance [m];
/// RSSI residual = rssi − expected_rssi(true distance) (RSSI unit; S Table 1 reads these).
struct FitStatistics {
  ErrorStats distance_error;
  ErrorStats rssi_residual;  ///< count 0 when the model has no inverse
};
[[nodiscard]] FitStatistics evaluate(const RangingModel& model, const std::vector<Sample>& samples);

/// Free-space (T eq. 1): r1 is fitted by least squares in the RSSI domain with n = 2, or
/// fixed to `r1` (Togashi's pre-measured RSSI at 1 m).
struct FreeSpaceOptions {
  std::optional<double> r1;  ///< fixed RSSI at 1 m instead of fitting it
  DistanceLimits limits;
  void validate() const;  ///< throws tagnav::Error naming the broken constraint
};
/// Log-distance: r1 and n fitted by linear least squares of rssi on −10 log10(d).
struct LogDistanceOptions {
  DistanceLimits limits;
  void validate() const;
};
/// LS-SVM (S §3). Inputs are standardised; (γ, σ) minimise the closed-form LOO error.
struct LssvmOptions {
  lssvm::SearchOptions search;
  /// The (γ, σ) search runs on a stratified subsample of at most this many samples (cost
  /// O(n³) per candidate); γ is transferred to N samples as γ·n/N (same per-sample weight).
  std::size_t max_search_samples = 200;
  /// Above this many samples fit_lssvm refuses the exact O(N³) solve; use fit_lssvm_fixed_size.
  std::size_t max_exact_samples = 6000;
  std::size_t sigma_bins = 8;            ///< bins of the piecewise-constant σ_d(rssi), ≥ 1
  std::size_t min_samples_per_bin = 10;  ///< fewer bins when data are scarce, ≥ 1
  double min_sigma_distance = 0.01;      ///< floor of σ_d [m], > 0
  DistanceLimits limits;
  void validate() const;
};
/// Fixed-size (Nyström) LS-SVM for large raw sample sets.
struct FixedSizeOptions {
  LssvmOptions lssvm;              ///< search, σ bins and limits as for the exact model
  std::size_t prototypes = 100;    ///< quantile prototypes before pivoting, ≥ 2
  double pivot_tolerance = 1e-12;  ///< relative residual kernel variance to keep a prototype
  void validate() const;
};

/// What a fit did besides returning the model.
struct FitSummary {
  std::size_t samples = 0;
  // LS-SVM only:
  double gamma = 0.0;            ///< γ of the final solve
  double sigma = 0.0;            ///< σ (standardised units)
  double search_loo_rmse = 0.0;  ///< √(LOO MSE) at the optimum, on the search subsample [m]
  std::size_t search_samples = 0;
  int search_evaluations = 0;
  std::size_t prototypes = 0;  ///< retained kernel centres (N for the exact model)
};
template <class Model>
struct Fit {
  std::unique_ptr<Model> model;
  FitSummary summary;
};

/// All fitters throw tagnav::Error on unusable samples (see validate_samples; log models also
/// need distance > 0 and two distinct distances) and on numerical failure.
[[nodiscard]] Fit<FreeSpaceModel> fit_free_space(const SampleSet& set,
                                                 const FreeSpaceOptions& options = {});
[[nodiscard]] Fit<LogDistanceModel> fit_log_distance(const SampleSet& set,
                                                     const LogDistanceOptions& options = {});
[[nodiscard]] Fit<LssvmModel> fit_lssvm(const SampleSet& set, const LssvmOptions& options = {});
[[nodiscard]] Fit<LssvmModel> fit_lssvm_fixed_size(const SampleSet& set,
                                                   const FixedSizeOptions& options = {});

/// Model choice by name, for the CLI and experiment code.
enum class ModelKind { kFreeSpace, kLogDistance, kLssvm, kLssvmFixedSize };
/// "free-space", "log-distance", "lssvm", "lssvm-fixed-size"; throws tagnav::Error otherwise.
[[nodiscard]] ModelKind parse_model_kind(const std::string& name);
[[nodiscard]] std::string to_string(ModelKind kind);

struct CalibrationOptions {
  FreeSpaceOptions free_space;
  LogDistanceOptions log_distance;
  LssvmOptions lssvm;
  FixedSizeOptions fixed_size;
  void validate() const;
};
[[nodiscard]] Fit<RangingModel> fit_model(ModelKind kind, const SampleSet& set,
                                          const CalibrationOptions& options = {});

/// k-fold cross-validation: samples shuffled with a fixed seed (mt19937_64, Fisher–Yates),
/// split into `folds` near-equal folds; each fold is predicted by a model fitted on the
/// others (hyper-parameters re-searched). Statistics pool all out-of-fold errors.
struct CrossValidationOptions {
  int folds = 5;               ///< ≥ 2 and ≤ number of samples
  std::uint64_t seed = 20240;  ///< shuffling seed
  void validate() const;
};
[[nodiscard]] FitStatistics cross_validate(ModelKind kind, const SampleSet& set,
                                           const CalibrationOptions& options = {},
                                           const CrossValidationOptions& cv = {});

/// One model's errors on its training set and on an independent test set (S Table 1).
struct ModelComparison {
  ModelKind kind = ModelKind::kLogDistance;
  FitSummary summary;
  FitStatistics train;
  FitStatistics test;
};
/// Fits each of `kinds` on `train` and evaluates on `train` and `test` — the call
/// `tagnav reproduce song --table 1` needs per channel.
[[nodiscard]] std::vector<ModelComparison> compare_models(
    const SampleSet& train, const SampleSet& test,
    const std::vector<ModelKind>& kinds = {ModelKind::kLogDistance, ModelKind::kLssvm},
    const CalibrationOptions& options = {});

}  // namespace tagnav::ranging
