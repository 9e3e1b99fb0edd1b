// Result ("summary") of the FSUGW solver.
#pragma once

#include <Eigen/Core>
#include <mamm/ot/factored_plan.hpp>
#include <string>
#include <vector>

namespace mamm::ot {

/// How a solve ended.
enum class FsugwStatus {
  /// Every iteration ran (tolerance = 0), or the tolerance was reached.
  Success,
  /// tolerance > 0 was not reached within `iterations`, or (balanced path) a Sinkhorn projection
  /// did not reach sinkhorn_tolerance within sinkhorn_iterations. The plan is the last iterate.
  NoConvergence,
  /// A NaN or infinity appeared (should not happen for valid input); the plan is the last finite
  /// iterate, or empty when there was none.
  NumericalIssue,
  /// An argument or option was out of range; nothing was computed and the plan is empty.
  InvalidInput,
};

/// "success", "no_convergence", "numerical_issue" or "invalid_input".
[[nodiscard]] const char* to_string(FsugwStatus status);

/// The loss terms of a plan T (#patches_y by #patches_x), unscaled, and the weighted objective
/// F(T) of FsugwOptions (which includes kappa).
struct FsugwTerms {
  double gw = 0;         ///< GW(T) = sum (D_Y[i,j] - D_X[k,l])^2 T[i,k] T[j,l].
  double w = 0;          ///< <C, T>; 0 when C is empty.
  double kl = 0;         ///< KL(T^T 1 || b) (generalised, >= 0); reported also when balanced.
  double entropy = 0;    ///< H(T) = -sum T (log T - 1), with 0 log 0 = 0.
  double objective = 0;  ///< kappa (alpha gw + (1 - alpha) w + lambda kl) - epsilon entropy;
                         ///< the KL term is left out when lambda = +infinity.
};

/// What solve_fsugw returns (read like Ceres' Solver::Summary).
template <typename Scalar>
struct FsugwResult {
  /// #patches_y by #patches_x plan; rows = control/output patches (sum to a), columns = original
  /// patches. Empty on InvalidInput.
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> plan;
  FsugwTerms initial;  ///< Terms of the initial (projected) plan.
  FsugwTerms final;    ///< Terms of the returned plan.
  double kappa = 1;    ///< The scale of the non-entropy terms (#patches_y or 1).
  double step = 0;     ///< The step size s used.
  int iterations = 0;  ///< Mirror-descent iterations done.
  /// Objective F after 0, 1, ..., iterations iterations (iterations + 1 entries).
  std::vector<double> trace;
  double last_change = 0;       ///< ||T_new - T||_F / ||T||_F of the last iteration.
  int sinkhorn_iterations = 0;  ///< Balanced path: Sinkhorn iterations done, in total.
  /// The returned plan in factored form (factored_plan.hpp), filled by the low-rank path (factors
  /// given, lambda < infinity, tolerance 0, no trace); empty otherwise.
  FactoredPlan<Scalar> factored;
  FsugwStatus status = FsugwStatus::InvalidInput;
  std::string message;  ///< Why the solve ended; names the argument on InvalidInput.

  [[nodiscard]] bool ok() const { return status == FsugwStatus::Success; }
  /// One line, e.g. "fsugw 300x300: success, 25 iterations, objective 1.2e-01 -> 8.1e-02
  /// (gw 1.0e-02, w 3.1e-02, kl 2.0e-03, entropy 11.2), step 0.12".
  [[nodiscard]] std::string brief_report() const;
};

extern template struct FsugwResult<float>;
extern template struct FsugwResult<double>;

}  // namespace mamm::ot
