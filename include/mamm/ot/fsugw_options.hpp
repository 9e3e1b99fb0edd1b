// Options of the FSUGW solver (entropic fused semi-unbalanced Gromov-Wasserstein).
#pragma once

#include <string>

namespace mamm::ot {

/// How the mirror-descent step size s is chosen.
enum class StepRule {
  /// ALGORITHM.md §3 (recommended): on the first iteration only,
  /// s = min(4 / (max(smooth) - min(smooth)), 1 / (epsilon + kappa * lambda)), then kept fixed.
  /// `smooth` is the non-entropy part of the gradient over the entries that may move; in the
  /// balanced path (lambda = +infinity) the second bound is 1 / epsilon.
  Capped,
  /// s = 1 / epsilon: every step solves the entropic linearised problem exactly (Peyré et al.
  /// 2016; what POT's entropic_gromov_wasserstein runs).
  InverseEpsilon,
};

/// Which column marginal enters the GW gradient's column term 1 ((D_X .* D_X) nu)^T.
enum class GradientMarginal {
  /// nu = T^T 1, the plan's current column marginal: the exact gradient (ALGORITHM.md §2).
  Current,
  /// nu = b, the target column marginal, as POT 0.8.2's gwggrad does. Exact only when T^T 1 = b.
  Target,
};

/// Settings of solve_fsugw. The solver minimises, over plans T >= 0 with T 1 = a,
///
///   F(T) = kappa * [alpha * GW(T) + (1 - alpha) * <C, T> + lambda * KL(T^T 1 || b)] - epsilon *
///   H(T)
///
/// with GW(T) = sum_{i,j,k,l} (D_Y[i,j] - D_X[k,l])^2 T[i,k] T[j,l],
/// KL(nu || b) = sum_k nu_k log(nu_k / b_k) - nu_k + b_k, H(T) = -sum T (log T - 1), and
/// kappa = #patches_y when scale_by_rows (so epsilon acts per control patch), else 1.
/// lambda = +infinity replaces the KL term by the hard constraint T^T 1 = b.
struct FsugwOptions {
  /// Weight of the GW term against the linear (Wasserstein) term, in [0, 1]. With alpha = 1 the
  /// cost C may be empty (0 by 0). Default: 0.8.
  double alpha = 0.8;
  /// Weight of the soft column marginal KL(T^T 1 || b), >= 0; +infinity selects the balanced path
  /// (log-domain Sinkhorn projection onto both marginals). Default: 0.05.
  double lambda = 0.05;
  /// Entropy weight, > 0 and finite. With scale_by_rows the effective epsilon in the units of the
  /// unscaled objective is epsilon / #patches_y. Default: 1.0.
  double epsilon = 1.0;
  /// Mirror-descent iterations (gradient evaluations), >= 1. Default: 25.
  int iterations = 25;
  /// Early stop once ||T_new - T||_F <= tolerance * ||T||_F after an iteration; 0 runs every
  /// iteration (the recommended fixed schedule). >= 0. Default: 0.0.
  double tolerance = 0.0;
  /// Step size rule. Default: StepRule::Capped.
  StepRule step_rule = StepRule::Capped;
  /// Multiply every non-entropy term by kappa = #patches_y (ALGORITHM.md §3). Default: true.
  bool scale_by_rows = true;
  /// Column marginal used in the GW gradient. Default: GradientMarginal::Current.
  GradientMarginal gradient_marginal = GradientMarginal::Current;
  /// Balanced path only: most Sinkhorn iterations per mirror step, >= 1 (POT's default).
  /// Default: 1000.
  int sinkhorn_iterations = 1000;
  /// Balanced path only: a Sinkhorn projection stops once ||T^T 1 - b||_2 <= this, > 0 (POT's
  /// default). Default: 1e-9.
  double sinkhorn_tolerance = 1e-9;

  /// Evaluate the objective after every iteration (the per-iteration trace and `initial`). Off,
  /// only the final terms are computed: the iterates are the same, with fewer passes over the
  /// plan. Default: true.
  bool record_trace = true;

  /// Check D_Y and D_X in full (finite, nonnegative, symmetric: a pass over each). A caller that
  /// solves again with the same distances (the alignment's rounds of one stage) may turn it off
  /// after the first solve; shapes, C, a, b, the mask and the fixed rows are always checked.
  /// Default: true.
  bool check_distances = true;

  /// Threads for the plan-sized work (the GW products by column chunks, the fused mirror step by
  /// row blocks), the calling thread included, 1 to 64. The pieces are fixed (64 columns, 32 or 64
  /// rows) whatever the count, so the plan is bit-identical for every thread count. Small plans use
  /// one thread (waking the others costs more than it saves): below 2^13 entries on the low-rank
  /// factored path, below 2^17 on the others. Default: 1.
  int threads = 1;

  /// Checks every member. Returns an empty string when all are in range, else one message per
  /// out-of-range member, joined by "; " (e.g. "alpha must be in [0, 1] (got 1.5)").
  [[nodiscard]] std::string validate() const;
};

/// "capped" or "inverse_epsilon".
[[nodiscard]] const char* to_string(StepRule rule);
/// "current" or "target".
[[nodiscard]] const char* to_string(GradientMarginal marginal);

}  // namespace mamm::ot
