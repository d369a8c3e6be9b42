#pragma once
/// \file
/// The numerical core of LS-SVM regression in one input dimension (S §3 eq. 1–9):
/// the bordered system (eq. 6), its closed-form leave-one-out residuals, the (γ, σ) search
/// and the fixed-size (Nyström) reduced solve. Inputs are already standardised.
/// Derivations: docs/methods/ranging.md.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace tagnav::ranging::lssvm {

/// RBF kernel matrix Ω_ij = exp(−(a_i − b_j)² / (2 σ²)) (S eq. 7–8), σ > 0.
[[nodiscard]] Eigen::MatrixXd kernel_matrix(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                            double sigma);

/// Ω(x, x) computed on one triangle and mirrored (half the exponentials), exactly symmetric.
[[nodiscard]] Eigen::MatrixXd kernel_matrix_symmetric(const Eigen::VectorXd& x, double sigma);

/// Solution of S eq. (6): [0 1ᵀ; 1 Ω + I/γ] [b; α] = [0; y].
struct Solution {
  bool ok = false;  ///< false when Ω + I/γ was not numerically positive definite
  Eigen::VectorXd alpha;
  double bias = 0.0;
};

/// Solves eq. (6) through one Cholesky factorisation H = Ω + I/γ = L Lᵀ and two solves
/// (H η = 1, H ν = y; b = 1ᵀν / 1ᵀη; α = ν − b η). γ > 0; omega symmetric N×N, N ≥ 1.
[[nodiscard]] Solution solve(const Eigen::MatrixXd& omega, const Eigen::VectorXd& y, double gamma);

/// Samples grouped by exactly equal input (RSSI readings are quantised, so N samples of a
/// calibration have few distinct inputs U ≪ N).
struct GroupedSamples {
  Eigen::VectorXd inputs;           ///< the U distinct inputs, strictly ascending
  Eigen::VectorXd counts;           ///< c_u ≥ 1: samples at inputs[u]
  Eigen::VectorXd mean_targets;     ///< ȳ_u: mean target of those samples
  std::vector<Eigen::Index> group;  ///< group (index into inputs) of each sample
};
/// Groups (x_k, y_k) by x_k (bitwise-equal doubles). x and y of equal size ≥ 1, finite.
[[nodiscard]] GroupedSamples group_equal_inputs(const Eigen::VectorXd& x, const Eigen::VectorXd& y);

/// S eq. (6) over all N samples, solved exactly on the U distinct inputs. For samples k in a
/// group u, eq. (5) gives α_k = γ e_k with e_k = y_k − f(x_u), so the group's kernel
/// coefficient A_u = Σ_{k∈u} α_k = γ c_u (ȳ_u − f(x_u)), and eq. (6) reduces to
///   [0 1ᵀ; 1 Ω_U + D⁻¹/γ] [b; A] = [0; ȳ],  D = diag(c_u),  Ω_U the U×U kernel matrix,
/// one U×U Cholesky instead of an N×N one (O(N + U³) time, O(U²) memory). Returns alpha = A (one
/// coefficient per distinct input, the weights of eq. (9)) and b, the same as summing solve()'s
/// α over each group, up to rounding. γ > 0; omega_distinct = kernel_matrix(groups.inputs, ·).
[[nodiscard]] Solution solve_grouped(const Eigen::MatrixXd& omega_distinct,
                                     const GroupedSamples& groups, double gamma);

/// eq. (9) at the training inputs: f_k = Σ_j α_j Ω_kj + b.
[[nodiscard]] Eigen::VectorXd fitted(const Eigen::MatrixXd& omega, const Solution& solution);

/// Closed-form leave-one-out residuals r_k = y_k − f^(−k)(x_k) = α_k / (A⁻¹)_kk, with A the
/// bordered matrix of eq. (6) and (A⁻¹)_kk = (H⁻¹)_kk − (H⁻¹1)_k² / (1ᵀH⁻¹1).
struct LooResult {
  bool ok = false;
  Solution solution;
  Eigen::VectorXd residuals;  ///< r_k [unit of y]
  double mse = 0.0;           ///< mean of r_k²
};
[[nodiscard]] LooResult leave_one_out(const Eigen::MatrixXd& omega, const Eigen::VectorXd& y,
                                      double gamma);

/// Grid + local search over (log10 γ, log10 σ) minimising the closed-form LOO MSE.
struct SearchOptions {
  double log10_gamma_min = -1.0;  ///< grid of γ in decades
  double log10_gamma_max = 6.0;
  int gamma_points = 8;           ///< ≥ 2
  double log10_sigma_min = -2.0;  ///< grid of σ (standardised input units) in decades
  double log10_sigma_max = 0.7;
  int sigma_points = 8;            ///< ≥ 2
  double min_step_decades = 0.02;  ///< local search stops below this step, > 0
  int max_local_evaluations = 40;  ///< ≥ 0
  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
};
struct SearchResult {
  bool ok = false;  ///< false if no candidate gave a positive definite system
  double gamma = 0.0;
  double sigma = 0.0;
  double loo_mse = 0.0;
  int evaluations = 0;  ///< number of (γ, σ) candidates solved
};
[[nodiscard]] SearchResult search_hyper_parameters(const Eigen::VectorXd& x,
                                                   const Eigen::VectorXd& y,
                                                   const SearchOptions& options);

/// Indices of `count` points spread evenly over the inputs sorted ascending (ties broken by
/// index): a deterministic stratified subsample. Returns all indices when count ≥ x.size().
[[nodiscard]] std::vector<std::size_t> stratified_subsample(const Eigen::VectorXd& x,
                                                            std::size_t count);

/// Fixed-size LS-SVM (Suykens et al. 2002, §6.4) with Nyström features. Prototypes
/// `candidates` are reduced by a pivoted Cholesky of their kernel matrix (dropping those whose
/// residual kernel variance falls below `pivot_tolerance`), then the primal ridge problem
///   min ½‖w‖² + ½γ Σ (y_k − wᵀφ̂(x_k) − b)²,  φ̂(x) = L⁻¹ k_P(x), K_PP = L Lᵀ,
/// is solved from its (r+1)×(r+1) normal equations. Prediction: f(x) = Σ_j β_j K(x, p_j) + b
/// with β = L⁻ᵀ w. With all N distinct training inputs as prototypes it equals eq. (6).
struct FixedSizeSolution {
  bool ok = false;
  Eigen::VectorXd centres;  ///< retained prototypes, ascending
  Eigen::VectorXd beta;     ///< coefficients of the kernel terms
  double bias = 0.0;
  Eigen::VectorXd residuals;  ///< training residuals y_k − f(x_k)
};
[[nodiscard]] FixedSizeSolution solve_fixed_size(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                                 const Eigen::VectorXd& candidates, double gamma,
                                                 double sigma, double pivot_tolerance = 1e-12);

/// `count` prototype candidates at the (count) evenly spaced quantiles of x, duplicates
/// removed (so fewer when x has ties, e.g. integer RSSI), ascending.
[[nodiscard]] Eigen::VectorXd quantile_prototypes(const Eigen::VectorXd& x, std::size_t count);

}  // namespace tagnav::ranging::lssvm
