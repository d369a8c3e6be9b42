#include "tagnav/ranging/lssvm_solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::ranging::lssvm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rows of the N×r feature matrix formed at a time in the fixed-size solve: bounds memory at
// 2048·r doubles while keeping the triangular solves and rank updates BLAS-3 sized.
constexpr Eigen::Index kChunkRows = 2048;

// Cholesky of H = Ω + I/γ in place (the caller's copy), as S eq. (6) needs it.
bool factorise(const Eigen::MatrixXd& omega, double gamma, Eigen::LLT<Eigen::MatrixXd>& llt) {
  Eigen::MatrixXd h = omega;
  h.diagonal().array() += 1.0 / gamma;
  llt.compute(h);
  return llt.info() == Eigen::Success;
}

// Bias and α from the factorisation: two solves H η = 1, H ν = y (Suykens et al. 2002 §3.2),
// then the first block row of eq. (6), 1ᵀα = 0, gives b = 1ᵀν / 1ᵀη and α = ν − b η.
Solution from_factor(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::VectorXd& y,
                     Eigen::VectorXd* eta_out) {
  const Eigen::Index n = y.size();
  Eigen::MatrixXd rhs(n, 2);
  rhs.col(0).setOnes();
  rhs.col(1) = y;
  const Eigen::MatrixXd sol = llt.solve(rhs);
  Solution s;
  const double one_eta = sol.col(0).sum();
  if (!(one_eta > 0.0) || !std::isfinite(one_eta)) return s;
  s.bias = sol.col(1).sum() / one_eta;
  s.alpha = sol.col(1) - s.bias * sol.col(0);
  s.ok = s.alpha.allFinite() && std::isfinite(s.bias);
  if (eta_out != nullptr) *eta_out = sol.col(0);
  return s;
}

// In-place inverse of a lower-triangular matrix by recursive 2×2 blocking,
// inv([A 0; B C]) = [A⁻¹ 0; −C⁻¹ B A⁻¹  C⁻¹]: n³/3 flops in matrix products, against n³ for a
// triangular solve with the identity as right-hand side. Only the lower triangle is used/set.
void invert_lower(Eigen::Ref<Eigen::MatrixXd> l) {
  const Eigen::Index n = l.rows();
  constexpr Eigen::Index kLeaf = 48;  // below this, plain substitution is faster
  if (n <= kLeaf) {
    Eigen::MatrixXd inv = Eigen::MatrixXd::Identity(n, n);
    l.triangularView<Eigen::Lower>().solveInPlace(inv);
    l.triangularView<Eigen::Lower>() = inv;
    return;
  }
  const Eigen::Index n1 = n / 2, n2 = n - n1;
  invert_lower(l.topLeftCorner(n1, n1));
  invert_lower(l.bottomRightCorner(n2, n2));
  const Eigen::MatrixXd b_ainv =
      l.bottomLeftCorner(n2, n1) * l.topLeftCorner(n1, n1).triangularView<Eigen::Lower>();
  l.bottomLeftCorner(n2, n1).noalias() =
      -(l.bottomRightCorner(n2, n2).triangularView<Eigen::Lower>() * b_ainv);
}

}  // namespace

Eigen::MatrixXd kernel_matrix_symmetric(const Eigen::VectorXd& x, double sigma) {
  TAGNAV_CHECK(sigma > 0.0, "kernel width must be > 0");
  const double c = 1.0 / (2.0 * sigma * sigma);  // S eq. (8)
  const Eigen::Index n = x.size();
  Eigen::MatrixXd k(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    k.col(j).tail(n - j) = (-(x.tail(n - j).array() - x[j]).square() * c).exp();
  }
  k.triangularView<Eigen::StrictlyUpper>() = k.transpose();
  return k;
}

Eigen::MatrixXd kernel_matrix(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double sigma) {
  TAGNAV_CHECK(sigma > 0.0, "kernel width must be > 0");
  const double c = 1.0 / (2.0 * sigma * sigma);  // S eq. (8)
  Eigen::MatrixXd k(a.size(), b.size());
  for (Eigen::Index j = 0; j < b.size(); ++j) {
    k.col(j) = (-(a.array() - b[j]).square() * c).exp();
  }
  return k;
}

Solution solve(const Eigen::MatrixXd& omega, const Eigen::VectorXd& y, double gamma) {
  TAGNAV_CHECK(omega.rows() == y.size() && omega.cols() == y.size(), "size mismatch");
  TAGNAV_CHECK(gamma > 0.0 && y.size() >= 1, "gamma > 0 and N >= 1 required");
  Eigen::LLT<Eigen::MatrixXd> llt;
  if (!factorise(omega, gamma, llt)) return {};
  return from_factor(llt, y, nullptr);
}

GroupedSamples group_equal_inputs(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  TAGNAV_CHECK(x.size() == y.size() && x.size() >= 1, "need >= 1 matched samples");
  const Eigen::Index n = x.size();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(),
            [&](Eigen::Index a, Eigen::Index b) { return x[a] < x[b] || (x[a] == x[b] && a < b); });
  GroupedSamples g;
  g.group.resize(static_cast<std::size_t>(n));
  std::vector<double> inputs, counts, sums;
  for (const Eigen::Index k : order) {
    if (inputs.empty() || x[k] != inputs.back()) {
      inputs.push_back(x[k]);
      counts.push_back(0.0);
      sums.push_back(0.0);
    }
    counts.back() += 1.0;
    sums.back() += y[k];
    g.group[static_cast<std::size_t>(k)] = static_cast<Eigen::Index>(inputs.size()) - 1;
  }
  const auto u = static_cast<Eigen::Index>(inputs.size());
  g.inputs = Eigen::Map<const Eigen::VectorXd>(inputs.data(), u);
  g.counts = Eigen::Map<const Eigen::VectorXd>(counts.data(), u);
  g.mean_targets = Eigen::Map<const Eigen::VectorXd>(sums.data(), u).array() / g.counts.array();
  return g;
}

Solution solve_grouped(const Eigen::MatrixXd& omega_distinct, const GroupedSamples& groups,
                       double gamma) {
  const Eigen::Index u = groups.inputs.size();
  TAGNAV_CHECK(omega_distinct.rows() == u && omega_distinct.cols() == u &&
                   groups.counts.size() == u && groups.mean_targets.size() == u,
               "size mismatch");
  TAGNAV_CHECK(gamma > 0.0 && u >= 1, "gamma > 0 and U >= 1 required");
  // H_U = Ω_U + D⁻¹/γ: the per-sample regularisation 1/γ of eq. (6), summed over c_u equal rows.
  Eigen::MatrixXd h = omega_distinct;
  h.diagonal().array() += 1.0 / (gamma * groups.counts.array());
  const Eigen::LLT<Eigen::MatrixXd> llt(h);
  if (llt.info() != Eigen::Success) return {};
  return from_factor(llt, groups.mean_targets, nullptr);
}

Eigen::VectorXd fitted(const Eigen::MatrixXd& omega, const Solution& solution) {
  return (omega * solution.alpha).array() + solution.bias;  // eq. (9) at the x_k
}

LooResult leave_one_out(const Eigen::MatrixXd& omega, const Eigen::VectorXd& y, double gamma) {
  TAGNAV_CHECK(omega.rows() == y.size() && omega.cols() == y.size(), "size mismatch");
  TAGNAV_CHECK(gamma > 0.0 && y.size() >= 2, "gamma > 0 and N >= 2 required");
  LooResult out;
  Eigen::LLT<Eigen::MatrixXd> llt;
  if (!factorise(omega, gamma, llt)) return out;
  Eigen::VectorXd eta;
  out.solution = from_factor(llt, y, &eta);
  if (!out.solution.ok) return out;
  // (H⁻¹)_kk = ‖column k of L⁻¹‖² since H⁻¹ = L⁻ᵀ L⁻¹.
  const Eigen::Index n = y.size();
  Eigen::MatrixXd l_inv = llt.matrixLLT();
  invert_lower(l_inv);
  const Eigen::VectorXd h_inv_diag =
      Eigen::MatrixXd(l_inv.triangularView<Eigen::Lower>()).colwise().squaredNorm().transpose();
  // α-block of A⁻¹ for the bordered A = [0 1ᵀ; 1 H]: H⁻¹ − η ηᵀ / (1ᵀη) (Schur complement).
  const double one_eta = eta.sum();
  const Eigen::VectorXd a_inv_diag = h_inv_diag.array() - eta.array().square() / one_eta;
  if (!(a_inv_diag.minCoeff() > 0.0)) return out;
  out.residuals = out.solution.alpha.array() / a_inv_diag.array();  // r_k = α_k / (A⁻¹)_kk
  out.mse = out.residuals.squaredNorm() / static_cast<double>(n);
  out.ok = std::isfinite(out.mse);
  return out;
}

void SearchOptions::validate() const {
  auto require = [](bool ok, const char* field, const char* what) {
    if (!ok) throw Error("", 0, field, what);
  };
  require(std::isfinite(log10_gamma_min) && std::isfinite(log10_gamma_max) &&
              log10_gamma_max > log10_gamma_min,
          "log10_gamma_max", "must be finite and > log10_gamma_min");
  require(std::isfinite(log10_sigma_min) && std::isfinite(log10_sigma_max) &&
              log10_sigma_max > log10_sigma_min,
          "log10_sigma_max", "must be finite and > log10_sigma_min");
  require(gamma_points >= 2, "gamma_points", "must be >= 2");
  require(sigma_points >= 2, "sigma_points", "must be >= 2");
  require(min_step_decades > 0.0, "min_step_decades", "must be > 0");
  require(max_local_evaluations >= 0, "max_local_evaluations", "must be >= 0");
}

SearchResult search_hyper_parameters(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                     const SearchOptions& options) {
  options.validate();
  TAGNAV_CHECK(x.size() == y.size() && x.size() >= 3, "need >= 3 matched samples");
  const Eigen::Index n = x.size();
  Eigen::MatrixXd d2(n, n);  // squared input distances, shared by every σ
  for (Eigen::Index j = 0; j < n; ++j) d2.col(j) = (x.array() - x[j]).square();

  SearchResult best;
  best.loo_mse = kInf;
  std::map<std::pair<long, long>, double> visited;  // memo on a 1e-6-decade lattice
  double cached_ls = kInf;  // Ω depends on σ only: reuse it across γ (grid inner loop)
  Eigen::MatrixXd omega;
  auto evaluate = [&](double lg, double ls) {
    const auto key = std::make_pair(std::lround(lg * 1e6), std::lround(ls * 1e6));
    if (const auto it = visited.find(key); it != visited.end()) return it->second;
    const double sigma = std::pow(10.0, ls);
    const double gamma = std::pow(10.0, lg);
    if (ls != cached_ls) {
      omega = (-d2.array() / (2.0 * sigma * sigma)).exp();
      cached_ls = ls;
    }
    const LooResult loo = leave_one_out(omega, y, gamma);
    ++best.evaluations;
    const double mse = loo.ok ? loo.mse : kInf;
    visited.emplace(key, mse);
    if (mse < best.loo_mse) {
      best.loo_mse = mse;
      best.gamma = gamma;
      best.sigma = sigma;
      best.ok = true;
    }
    return mse;
  };

  const double step_g =
      (options.log10_gamma_max - options.log10_gamma_min) / (options.gamma_points - 1);
  const double step_s =
      (options.log10_sigma_max - options.log10_sigma_min) / (options.sigma_points - 1);
  double lg_best = options.log10_gamma_min;
  double ls_best = options.log10_sigma_min;
  double f_best = kInf;
  for (int i = 0; i < options.sigma_points; ++i) {
    for (int j = 0; j < options.gamma_points; ++j) {
      const double ls = options.log10_sigma_min + i * step_s;
      const double lg = options.log10_gamma_min + j * step_g;
      const double f = evaluate(lg, ls);
      if (f < f_best) {
        f_best = f;
        lg_best = lg;
        ls_best = ls;
      }
    }
  }
  if (!best.ok) return best;

  // Local refinement: compass (pattern) search in log space, starting at half the grid
  // spacing, moving to the best improving neighbour, halving the steps when none improves.
  // It may leave the grid by at most one grid step on each side.
  const double lg_lo = options.log10_gamma_min - step_g, lg_hi = options.log10_gamma_max + step_g;
  const double ls_lo = options.log10_sigma_min - step_s, ls_hi = options.log10_sigma_max + step_s;
  double dg = step_g / 2.0, ds = step_s / 2.0;
  const int budget = best.evaluations + options.max_local_evaluations;
  while ((dg >= options.min_step_decades || ds >= options.min_step_decades) &&
         best.evaluations < budget) {
    const std::pair<double, double> moves[] = {{lg_best + dg, ls_best},
                                               {lg_best - dg, ls_best},
                                               {lg_best, ls_best + ds},
                                               {lg_best, ls_best - ds}};
    double f_move = f_best;
    std::pair<double, double> to{lg_best, ls_best};
    for (const auto& [lg, ls] : moves) {
      if (lg < lg_lo || lg > lg_hi || ls < ls_lo || ls > ls_hi) continue;
      if (best.evaluations >= budget) break;
      const double f = evaluate(lg, ls);
      if (f < f_move) {
        f_move = f;
        to = {lg, ls};
      }
    }
    if (f_move < f_best) {
      f_best = f_move;
      lg_best = to.first;
      ls_best = to.second;
    } else {
      dg /= 2.0;
      ds /= 2.0;
    }
  }
  return best;
}

std::vector<std::size_t> stratified_subsample(const Eigen::VectorXd& x, std::size_t count) {
  const auto n = static_cast<std::size_t>(x.size());
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (count >= n) return order;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return x[static_cast<Eigen::Index>(a)] < x[static_cast<Eigen::Index>(b)] ||
           (x[static_cast<Eigen::Index>(a)] == x[static_cast<Eigen::Index>(b)] && a < b);
  });
  std::vector<std::size_t> picked(count);
  for (std::size_t i = 0; i < count; ++i) {
    // Midpoints of count equal strata of the sorted inputs.
    picked[i] = order[static_cast<std::size_t>(
        (static_cast<double>(i) + 0.5) * static_cast<double>(n) / static_cast<double>(count))];
  }
  return picked;
}

Eigen::VectorXd quantile_prototypes(const Eigen::VectorXd& x, std::size_t count) {
  TAGNAV_CHECK(x.size() >= 1 && count >= 1, "need data and count >= 1");
  std::vector<double> sorted(x.data(), x.data() + x.size());
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> picked;
  picked.reserve(count);
  const double last = static_cast<double>(sorted.size() - 1);
  for (std::size_t i = 0; i < count; ++i) {
    const double q = count == 1 ? 0.5 : static_cast<double>(i) / static_cast<double>(count - 1);
    // Data points themselves (no interpolation), so count = N reproduces the inputs.
    const double value = sorted[static_cast<std::size_t>(std::lround(q * last))];
    if (picked.empty() || value != picked.back()) picked.push_back(value);
  }
  return Eigen::Map<const Eigen::VectorXd>(picked.data(), static_cast<Eigen::Index>(picked.size()));
}

FixedSizeSolution solve_fixed_size(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                   const Eigen::VectorXd& candidates, double gamma, double sigma,
                                   double pivot_tolerance) {
  TAGNAV_CHECK(x.size() == y.size() && x.size() >= 2, "need >= 2 matched samples");
  TAGNAV_CHECK(candidates.size() >= 1 && gamma > 0.0 && sigma > 0.0, "bad fixed-size inputs");
  FixedSizeSolution out;
  const Eigen::Index m = candidates.size();
  const Eigen::Index n = x.size();

  // Pivoted (greedy) Cholesky of K_cc: each step keeps the candidate with the largest residual
  // kernel variance; candidates whose kernel function is numerically in the span of those kept
  // (variance < tolerance, kernel diagonal = 1) are dropped, which keeps L well conditioned.
  const Eigen::MatrixXd k_cc = kernel_matrix(candidates, candidates, sigma);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd residual = Eigen::VectorXd::Ones(m);
  std::vector<Eigen::Index> kept;
  std::vector<bool> used(static_cast<std::size_t>(m), false);
  for (Eigen::Index r = 0; r < m; ++r) {
    Eigen::Index j = -1;
    double largest = -1.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (!used[static_cast<std::size_t>(i)] && residual[i] > largest) {
        largest = residual[i];
        j = i;
      }
    }
    if (j < 0 || largest < pivot_tolerance) break;
    used[static_cast<std::size_t>(j)] = true;
    kept.push_back(j);
    Eigen::VectorXd column = k_cc.col(j) - g.leftCols(r) * g.row(j).leftCols(r).transpose();
    column /= std::sqrt(largest);
    for (Eigen::Index i = 0; i < m; ++i) {
      if (used[static_cast<std::size_t>(i)] && i != j) column[i] = 0.0;
    }
    g.col(r) = column;
    residual -= column.cwiseAbs2();
    residual[j] = 0.0;
  }
  const auto rank = static_cast<Eigen::Index>(kept.size());
  Eigen::VectorXd centres(rank);
  Eigen::MatrixXd l(rank, rank);  // K_PP = L Lᵀ in pivot order (lower triangular)
  for (Eigen::Index a = 0; a < rank; ++a) {
    centres[a] = candidates[kept[static_cast<std::size_t>(a)]];
    l.row(a) = g.row(kept[static_cast<std::size_t>(a)]).leftCols(rank);
  }

  // Normal equations of the primal ridge problem with Nyström features φ̂ = L⁻¹ k_P(x):
  // [ΦᵀΦ + I/γ, Φᵀ1; 1ᵀΦ, N] [w; b] = [Φᵀy; 1ᵀy], accumulated over row chunks.
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(rank, rank);  // ΦᵀΦ, lower triangle
  Eigen::VectorXd phi_one = Eigen::VectorXd::Zero(rank);     // Φᵀ1
  Eigen::VectorXd phi_y = Eigen::VectorXd::Zero(rank);       // Φᵀy
  const auto lower = l.triangularView<Eigen::Lower>();
  for (Eigen::Index start = 0; start < n; start += kChunkRows) {
    const Eigen::Index rows = std::min(kChunkRows, n - start);
    const Eigen::VectorXd xs = x.segment(start, rows);
    Eigen::MatrixXd phi_t = kernel_matrix(centres, xs, sigma);  // r × rows = K_P,chunk
    lower.solveInPlace(phi_t);                                  // L⁻¹ K_P,chunk
    gram.selfadjointView<Eigen::Lower>().rankUpdate(phi_t);
    phi_one += phi_t.rowwise().sum();
    phi_y += phi_t * y.segment(start, rows);
  }
  Eigen::MatrixXd sym(rank + 1, rank + 1);
  sym.topLeftCorner(rank, rank) = gram.selfadjointView<Eigen::Lower>();
  sym.topLeftCorner(rank, rank).diagonal().array() += 1.0 / gamma;
  sym.col(rank).head(rank) = phi_one;
  sym.row(rank).head(rank) = phi_one.transpose();
  sym(rank, rank) = static_cast<double>(n);
  Eigen::VectorXd rhs(rank + 1);
  rhs.head(rank) = phi_y;
  rhs[rank] = y.sum();
  const Eigen::LLT<Eigen::MatrixXd> llt(sym);
  if (llt.info() != Eigen::Success) return out;
  const Eigen::VectorXd wb = llt.solve(rhs);
  const Eigen::VectorXd beta = l.transpose().triangularView<Eigen::Upper>().solve(wb.head(rank));
  out.bias = wb[rank];

  // Sorted centres for the prediction window (LssvmModel), β permuted alike.
  std::vector<Eigen::Index> order(static_cast<std::size_t>(rank));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(),
            [&](Eigen::Index a, Eigen::Index b) { return centres[a] < centres[b]; });
  out.centres.resize(rank);
  out.beta.resize(rank);
  for (Eigen::Index a = 0; a < rank; ++a) {
    out.centres[a] = centres[order[static_cast<std::size_t>(a)]];
    out.beta[a] = beta[order[static_cast<std::size_t>(a)]];
  }
  out.residuals.resize(n);
  for (Eigen::Index start = 0; start < n; start += kChunkRows) {
    const Eigen::Index rows = std::min(kChunkRows, n - start);
    const Eigen::VectorXd xs = x.segment(start, rows);
    out.residuals.segment(start, rows) =
        y.segment(start, rows).array() -
        ((kernel_matrix(xs, out.centres, sigma) * out.beta).array() + out.bias);
  }
  out.ok = out.beta.allFinite() && std::isfinite(out.bias);
  return out;
}

}  // namespace tagnav::ranging::lssvm
