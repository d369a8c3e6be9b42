#include "tagnav/ranging/calibration.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/ranging/lssvm_solver.hpp"

namespace tagnav::ranging {
namespace {

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw Error("", 0, field, what);
}

// Log models need log10(d): every distance must be > 0.
void require_positive_distances(const SampleSet& set, const char* model) {
  for (const Sample& s : set.samples) {
    if (!(s.distance > 0.0)) {
      throw Error(set.source, s.line, "distance",
                  std::string("the ") + model + " model needs distance > 0 m (log10 d)");
    }
  }
}

struct Standardised {
  double mean = 0.0;
  double scale = 1.0;
  Eigen::VectorXd u;  // standardised RSSI
  Eigen::VectorXd y;  // distance [m]
  double rssi_min = 0.0, rssi_max = 0.0;
};

Standardised standardise(const SampleSet& set) {
  const auto n = static_cast<Eigen::Index>(set.samples.size());
  Standardised s;
  Eigen::VectorXd x(n);
  s.y.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    x[i] = set.samples[static_cast<std::size_t>(i)].rssi;
    s.y[i] = set.samples[static_cast<std::size_t>(i)].distance;
  }
  s.mean = x.mean();
  s.scale = std::sqrt((x.array() - s.mean).square().mean());  // > 0: not all RSSI equal
  s.u = (x.array() - s.mean) / s.scale;
  s.rssi_min = x.minCoeff();
  s.rssi_max = x.maxCoeff();
  return s;
}

// Piecewise-constant σ_d(rssi): equal-count RSSI bins (split points moved off ties so every
// edge separates distinct RSSI values), RMS of the given residuals in each, floored.
void make_sigma_bins(std::vector<std::pair<double, double>> rssi_residual,
                     const LssvmOptions& options, LssvmParameters& p) {
  std::sort(rssi_residual.begin(), rssi_residual.end());
  const std::size_t n = rssi_residual.size();
  const std::size_t bins =
      std::max<std::size_t>(1, std::min(options.sigma_bins, n / options.min_samples_per_bin));
  std::vector<std::size_t> splits;  // start index of bins 1..B−1
  for (std::size_t b = 1; b < bins; ++b) {
    std::size_t s = b * n / bins;
    while (s < n && rssi_residual[s].first == rssi_residual[s - 1].first) ++s;
    if (s < n && (splits.empty() || s > splits.back())) splits.push_back(s);
  }
  p.sigma_edges.clear();
  p.sigma_values.clear();
  std::size_t begin = 0;
  for (std::size_t b = 0; b <= splits.size(); ++b) {
    const std::size_t end = b < splits.size() ? splits[b] : n;
    double sum2 = 0.0;
    for (std::size_t i = begin; i < end; ++i)
      sum2 += rssi_residual[i].second * rssi_residual[i].second;
    p.sigma_values.push_back(
        std::max(options.min_sigma_distance, std::sqrt(sum2 / static_cast<double>(end - begin))));
    if (end < n)
      p.sigma_edges.push_back(0.5 * (rssi_residual[end - 1].first + rssi_residual[end].first));
    begin = end;
  }
}

struct SearchOutcome {
  lssvm::SearchResult result;
  std::vector<std::size_t> subset;
  Eigen::VectorXd loo_residuals;  // at the optimum, on the subset
};

SearchOutcome search(const Standardised& s, const LssvmOptions& options,
                     const std::string& source) {
  SearchOutcome out;
  out.subset = lssvm::stratified_subsample(s.u, options.max_search_samples);
  const auto m = static_cast<Eigen::Index>(out.subset.size());
  Eigen::VectorXd us(m), ys(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    us[i] = s.u[static_cast<Eigen::Index>(out.subset[static_cast<std::size_t>(i)])];
    ys[i] = s.y[static_cast<Eigen::Index>(out.subset[static_cast<std::size_t>(i)])];
  }
  out.result = lssvm::search_hyper_parameters(us, ys, options.search);
  if (!out.result.ok) {
    throw Error(source, 0, "lssvm",
                "no (gamma, sigma) candidate gave a positive-definite LS-SVM system");
  }
  const auto loo = lssvm::leave_one_out(lssvm::kernel_matrix_symmetric(us, out.result.sigma), ys,
                                        out.result.gamma);
  TAGNAV_CHECK(loo.ok, "LOO at the selected optimum must succeed");
  out.loo_residuals = loo.residuals;
  return out;
}

LssvmParameters base_parameters(const Standardised& s, const LssvmOptions& options) {
  LssvmParameters p;
  p.rssi_mean = s.mean;
  p.rssi_scale = s.scale;
  p.rssi_min = s.rssi_min;
  p.rssi_max = s.rssi_max;
  p.limits = options.limits;
  return p;
}

}  // namespace

ErrorStats error_stats(const std::vector<double>& errors) {
  ErrorStats st;
  st.count = errors.size();
  if (errors.empty()) return st;
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sum2 = 0.0;
  for (const double e : errors) {
    sum += e;
    sum2 += e * e;
    st.max_abs = std::max(st.max_abs, std::abs(e));
  }
  st.mean = sum / n;
  st.rms = std::sqrt(sum2 / n);
  double var = 0.0;  // two-pass for accuracy
  for (const double e : errors) var += (e - st.mean) * (e - st.mean);
  st.std = std::sqrt(var / n);
  return st;
}

FitStatistics evaluate(const RangingModel& model, const std::vector<Sample>& samples) {
  std::vector<double> distance_errors, rssi_residuals;
  distance_errors.reserve(samples.size());
  for (const Sample& s : samples) {
    distance_errors.push_back(model.distance(s.rssi) - s.distance);
    const double expected = model.expected_rssi(s.distance);
    if (std::isfinite(expected)) rssi_residuals.push_back(s.rssi - expected);
  }
  return {error_stats(distance_errors), error_stats(rssi_residuals)};
}

void FreeSpaceOptions::validate() const {
  require(!r1 || std::isfinite(*r1), "r1", "must be finite");
  limits.validate();
}
void LogDistanceOptions::validate() const { limits.validate(); }
void LssvmOptions::validate() const {
  search.validate();
  require(max_search_samples >= 3, "max_search_samples", "must be >= 3");
  require(max_exact_samples >= 3, "max_exact_samples", "must be >= 3");
  require(sigma_bins >= 1, "sigma_bins", "must be >= 1");
  require(min_samples_per_bin >= 1, "min_samples_per_bin", "must be >= 1");
  require(std::isfinite(min_sigma_distance) && min_sigma_distance > 0.0, "min_sigma_distance",
          "must be finite and > 0 m");
  limits.validate();
}
void FixedSizeOptions::validate() const {
  lssvm.validate();
  require(prototypes >= 2, "prototypes", "must be >= 2");
  require(pivot_tolerance > 0.0 && pivot_tolerance < 1.0, "pivot_tolerance", "must be in (0, 1)");
}
void CalibrationOptions::validate() const {
  free_space.validate();
  log_distance.validate();
  lssvm.validate();
  fixed_size.validate();
}
void CrossValidationOptions::validate() const { require(folds >= 2, "folds", "must be >= 2"); }

Fit<FreeSpaceModel> fit_free_space(const SampleSet& set, const FreeSpaceOptions& options) {
  options.validate();
  validate_samples(set);
  require_positive_distances(set, "free-space");
  // T eq. (1) as r = r1 − 20 log10 d: least squares in the RSSI domain gives r1 as the mean of
  // r + 20 log10 d; σ_r from the residuals with N − p degrees of freedom.
  const double n = static_cast<double>(set.samples.size());
  double r1 = 0.0;
  if (options.r1) {
    r1 = *options.r1;
  } else {
    for (const Sample& s : set.samples) r1 += s.rssi + 20.0 * std::log10(s.distance);
    r1 /= n;
  }
  double rss = 0.0;
  for (const Sample& s : set.samples) {
    const double e = s.rssi - (r1 - 20.0 * std::log10(s.distance));
    rss += e * e;
  }
  const double dof = n - (options.r1 ? 0.0 : 1.0);
  Fit<FreeSpaceModel> fit;
  fit.model = std::make_unique<FreeSpaceModel>(r1, std::sqrt(rss / dof), options.limits);
  fit.summary.samples = set.samples.size();
  return fit;
}

Fit<LogDistanceModel> fit_log_distance(const SampleSet& set, const LogDistanceOptions& options) {
  options.validate();
  validate_samples(set);
  require_positive_distances(set, "log-distance");
  // r_k = r1 + n t_k with t_k = −10 log10 d_k: ordinary least squares in centred form.
  const double count = static_cast<double>(set.samples.size());
  double t_mean = 0.0, r_mean = 0.0;
  for (const Sample& s : set.samples) {
    t_mean += -10.0 * std::log10(s.distance);
    r_mean += s.rssi;
  }
  t_mean /= count;
  r_mean /= count;
  double stt = 0.0, str = 0.0;
  for (const Sample& s : set.samples) {
    const double dt = -10.0 * std::log10(s.distance) - t_mean;
    stt += dt * dt;
    str += dt * (s.rssi - r_mean);
  }
  if (!(stt > 0.0)) {
    throw Error(set.source, 0, "distance",
                "all samples are at the same distance: the path-loss exponent cannot be fitted");
  }
  const double n = str / stt;
  if (!(n > 0.0)) {
    std::ostringstream what;
    what << "fitted path-loss exponent n = " << n << " <= 0: RSSI does not fall with distance";
    throw Error(set.source, 0, "rssi", what.str());
  }
  const double r1 = r_mean - n * t_mean;
  double rss = 0.0;
  for (const Sample& s : set.samples) {
    const double e = s.rssi - (r1 - 10.0 * n * std::log10(s.distance));
    rss += e * e;
  }
  Fit<LogDistanceModel> fit;
  fit.model =
      std::make_unique<LogDistanceModel>(r1, n, std::sqrt(rss / (count - 2.0)), options.limits);
  fit.summary.samples = set.samples.size();
  return fit;
}

namespace {

// (RSSI, LOO residual) of every sample the hyper-parameter search used, at its optimum.
std::vector<std::pair<double, double>> loo_residuals_by_rssi(const SampleSet& set,
                                                             const SearchOutcome& found) {
  std::vector<std::pair<double, double>> out(found.subset.size());
  for (std::size_t i = 0; i < found.subset.size(); ++i) {
    out[i] = {set.samples[found.subset[i]].rssi, found.loo_residuals[static_cast<Eigen::Index>(i)]};
  }
  return out;
}

// The fitted model and its summary, shared by the exact and the fixed-size fits.
Fit<LssvmModel> lssvm_fit(std::size_t samples, double gamma, const SearchOutcome& found,
                          LssvmParameters parameters) {
  Fit<LssvmModel> fit;
  fit.summary.samples = samples;
  fit.summary.gamma = gamma;
  fit.summary.sigma = found.result.sigma;
  fit.summary.search_loo_rmse = std::sqrt(found.result.loo_mse);
  fit.summary.search_samples = found.subset.size();
  fit.summary.search_evaluations = found.result.evaluations;
  fit.summary.prototypes = parameters.centres.size();
  fit.model = std::make_unique<LssvmModel>(std::move(parameters));
  return fit;
}

}  // namespace

Fit<LssvmModel> fit_lssvm(const SampleSet& set, const LssvmOptions& options) {
  options.validate();
  validate_samples(set);
  const std::size_t n = set.samples.size();
  if (n > options.max_exact_samples) {
    throw Error(set.source, 0, "samples",
                std::to_string(n) + " samples exceed max_exact_samples = " +
                    std::to_string(options.max_exact_samples) +
                    " for the exact O(N^3) LS-SVM; use the fixed-size model");
  }
  const Standardised s = standardise(set);
  const SearchOutcome found = search(s, options, set.source);
  // γ weighs the summed squared errors (S eq. 2): keep the per-sample weight when the search
  // ran on a subsample of n_s points, γ_N = γ_s n_s / N (equal λ = 1/(Nγ) in ridge form).
  const double gamma =
      found.result.gamma * static_cast<double>(found.subset.size()) / static_cast<double>(n);
  // S eq. (6) over all n samples, solved on the distinct inputs (quantised RSSI: U ≪ n): equal
  // inputs share one kernel function, whose coefficient is the sum of their α, so the model
  // (strictly ascending centres, eq. 9) is the one of the n×n solve, at O(n + U³) cost.
  const lssvm::GroupedSamples groups = lssvm::group_equal_inputs(s.u, s.y);
  const lssvm::Solution solution = lssvm::solve_grouped(
      lssvm::kernel_matrix_symmetric(groups.inputs, found.result.sigma), groups, gamma);
  if (!solution.ok) {
    throw Error(set.source, 0, "lssvm", "the LS-SVM system (S eq. 6) is not positive definite");
  }

  LssvmParameters p = base_parameters(s, options);
  p.kind = "exact";
  p.kernel_sigma = found.result.sigma;
  p.gamma = gamma;
  p.bias = solution.bias;
  p.centres.assign(groups.inputs.data(), groups.inputs.data() + groups.inputs.size());
  p.coefficients.assign(solution.alpha.data(), solution.alpha.data() + solution.alpha.size());
  // σ_d from closed-form LOO residuals at the optimum (on the search subsample, which is all
  // samples when N ≤ max_search_samples).
  make_sigma_bins(loo_residuals_by_rssi(set, found), options, p);
  return lssvm_fit(n, gamma, found, std::move(p));
}

Fit<LssvmModel> fit_lssvm_fixed_size(const SampleSet& set, const FixedSizeOptions& options) {
  options.validate();
  validate_samples(set);
  const std::size_t n = set.samples.size();
  const Standardised s = standardise(set);
  const SearchOutcome found = search(s, options.lssvm, set.source);
  const double gamma =
      found.result.gamma * static_cast<double>(found.subset.size()) / static_cast<double>(n);
  const Eigen::VectorXd candidates = lssvm::quantile_prototypes(s.u, options.prototypes);
  const lssvm::FixedSizeSolution solution = lssvm::solve_fixed_size(
      s.u, s.y, candidates, gamma, found.result.sigma, options.pivot_tolerance);
  if (!solution.ok) {
    throw Error(set.source, 0, "lssvm", "the fixed-size LS-SVM normal equations are singular");
  }
  LssvmParameters p = base_parameters(s, options.lssvm);
  p.kind = "fixed-size";
  p.kernel_sigma = found.result.sigma;
  p.gamma = gamma;
  p.bias = solution.bias;
  p.centres.assign(solution.centres.data(), solution.centres.data() + solution.centres.size());
  p.coefficients.assign(solution.beta.data(), solution.beta.data() + solution.beta.size());

  // σ_d: with r + 1 ≪ N parameters the training residuals are nearly unbiased; inflate them by
  // sqrt(N / (N − r − 1)) for the fitted degrees of freedom. With few samples per parameter
  // fall back to the LOO residuals of the search subsample.
  const std::size_t params = p.centres.size() + 1;
  std::vector<std::pair<double, double>> rssi_residual;
  if (n > 2 * params) {
    const double inflate = std::sqrt(static_cast<double>(n) / static_cast<double>(n - params));
    rssi_residual.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      rssi_residual[i] = {set.samples[i].rssi,
                          inflate * solution.residuals[static_cast<Eigen::Index>(i)]};
    }
  } else {
    rssi_residual = loo_residuals_by_rssi(set, found);
  }
  make_sigma_bins(std::move(rssi_residual), options.lssvm, p);
  return lssvm_fit(n, gamma, found, std::move(p));
}

ModelKind parse_model_kind(const std::string& name) {
  if (name == "free-space") return ModelKind::kFreeSpace;
  if (name == "log-distance") return ModelKind::kLogDistance;
  if (name == "lssvm") return ModelKind::kLssvm;
  if (name == "lssvm-fixed-size") return ModelKind::kLssvmFixedSize;
  throw Error("", 0, "model",
              "unknown model '" + name +
                  "' (expected free-space, log-distance, lssvm or lssvm-fixed-size)");
}

std::string to_string(ModelKind kind) {
  switch (kind) {
    case ModelKind::kFreeSpace:
      return "free-space";
    case ModelKind::kLogDistance:
      return "log-distance";
    case ModelKind::kLssvm:
      return "lssvm";
    case ModelKind::kLssvmFixedSize:
      return "lssvm-fixed-size";
  }
  TAGNAV_CHECK(false, "unknown ModelKind");
  return {};
}

Fit<RangingModel> fit_model(ModelKind kind, const SampleSet& set,
                            const CalibrationOptions& options) {
  auto upcast = [](auto fit) {
    Fit<RangingModel> out;
    out.model = std::move(fit.model);
    out.summary = fit.summary;
    return out;
  };
  switch (kind) {
    case ModelKind::kFreeSpace:
      return upcast(fit_free_space(set, options.free_space));
    case ModelKind::kLogDistance:
      return upcast(fit_log_distance(set, options.log_distance));
    case ModelKind::kLssvm:
      return upcast(fit_lssvm(set, options.lssvm));
    case ModelKind::kLssvmFixedSize:
      return upcast(fit_lssvm_fixed_size(set, options.fixed_size));
  }
  TAGNAV_CHECK(false, "unknown ModelKind");
  return {};
}

FitStatistics cross_validate(ModelKind kind, const SampleSet& set,
                             const CalibrationOptions& options, const CrossValidationOptions& cv) {
  cv.validate();
  validate_samples(set);
  const std::size_t n = set.samples.size();
  const auto folds = static_cast<std::size_t>(cv.folds);
  if (folds > n) {
    throw Error(
        set.source, 0, "folds",
        std::to_string(folds) + " folds need at least as many samples, found " + std::to_string(n));
  }
  // Fisher–Yates with mt19937_64 and a modulo draw: the same permutation on every platform
  // (std::shuffle's distribution is implementation-defined).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(cv.seed);
  for (std::size_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng() % (i + 1)]);

  std::vector<double> distance_errors, rssi_residuals;
  for (std::size_t f = 0; f < folds; ++f) {
    const std::size_t begin = f * n / folds, end = (f + 1) * n / folds;
    SampleSet train, test;
    train.source = set.source + " (fold " + std::to_string(f + 1) + "/" + std::to_string(folds) +
                   " training part)";
    for (std::size_t i = 0; i < n; ++i) {
      (i >= begin && i < end ? test : train).samples.push_back(set.samples[order[i]]);
    }
    const auto fit = fit_model(kind, train, options);
    for (const Sample& s : test.samples) {
      distance_errors.push_back(fit.model->distance(s.rssi) - s.distance);
      const double expected = fit.model->expected_rssi(s.distance);
      if (std::isfinite(expected)) rssi_residuals.push_back(s.rssi - expected);
    }
  }
  return {error_stats(distance_errors), error_stats(rssi_residuals)};
}

std::vector<ModelComparison> compare_models(const SampleSet& train, const SampleSet& test,
                                            const std::vector<ModelKind>& kinds,
                                            const CalibrationOptions& options) {
  std::vector<ModelComparison> out;
  for (const ModelKind kind : kinds) {
    const auto fit = fit_model(kind, train, options);
    ModelComparison c;
    c.kind = kind;
    c.summary = fit.summary;
    c.train = evaluate(*fit.model, train.samples);
    c.test = evaluate(*fit.model, test.samples);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace tagnav::ranging
