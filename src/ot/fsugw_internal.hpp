// Internal to ot/: what the solver files (solve_fsugw.cpp, check_inputs.cpp, fsugw_kernels.cpp,
// solve_factored.cpp) share.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <mamm/ot/factored_plan.hpp>
#include <mamm/ot/fsugw_options.hpp>
#include <mamm/ot/fsugw_result.hpp>
#include <mamm/ot/low_rank.hpp>
#include <mamm/ot/plan_constraints.hpp>
#include <span>
#include <vector>

namespace mamm::parallel {
class Workers;
}

namespace mamm::ot::detail {

using parallel::Workers;

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

/// The checked constraint layout of one solve.
struct Layout {
  Eigen::Index ny = 0, nx = 0;
  bool masked = false;          // an effective mask (user mask and/or fixed rows) exists
  PlanMask allow;               // effective mask: user mask, fixed rows made one-hot
  std::vector<char> fixed;      // per row: 1 if fixed
  std::vector<char> reachable;  // per column: 1 if some free or fixed entry may be nonzero
};

/// True when every entry is finite: x * 0 is 0 for a finite x and NaN for an infinite or NaN one,
/// so the sum is finite exactly when all entries are. A vectorised sum: about 8x faster than
/// Eigen's allFinite (two subtractions and a comparison per entry) on a 1431 x 584 cost.
template <typename Derived>
bool all_finite(const Eigen::DenseBase<Derived>& x) {
  using S = typename Derived::Scalar;
  return std::isfinite((x.derived().array() * S(0)).sum());
}

/// exp with exp(-inf) = 0 exactly: Eigen's vectorised exp clamps its argument (to about -709 in
/// double, -88 in float) and so returns a tiny denormal for -infinity, which would put mass on a
/// masked entry.
template <typename Derived>
auto exp_or_zero(const Eigen::ArrayBase<Derived>& x) {
  using S = typename Derived::Scalar;
  return (x == -std::numeric_limits<S>::infinity()).select(S(0), x.exp());
}

/// The scalars of one solve's smooth term, smooth = kappa [alpha grad GW + (1 - alpha) C +
/// lambda log(nu / b)] (ALGORITHM.md §3), shared by both solver paths.
template <typename S>
struct SmoothWeights {
  SmoothWeights(const FsugwOptions& o, Eigen::Index ny)
      : balanced(std::isinf(o.lambda)),
        kappa(o.scale_by_rows ? static_cast<double>(ny) : 1.0),
        eps(static_cast<S>(o.epsilon)),
        alpha(static_cast<S>(o.alpha)),
        k_s(static_cast<S>(kappa)),
        lambda_k(balanced ? S(0) : k_s * static_cast<S>(o.lambda)),
        gemm_weight(-S(4) * k_s * alpha),
        c_weight(k_s * (S(1) - alpha)) {}

  bool balanced;
  double kappa;
  S eps, alpha, k_s, lambda_k;
  S gemm_weight;  ///< of G = D_Y T D_X
  S c_weight;     ///< of C

  /// col_term = kappa [2 alpha (D_X.*D_X) nu' + lambda log(nu / b)] with nu' = b (Target) or the
  /// plan's nu (c_true = (D_X.*D_X) nu); 0 on columns no entry can reach (never used).
  void column_terms(const Layout& layout, GradientMarginal marginal, const Mat<S>& DX2,
                    const Vec<S>& b, const Vec<S>& log_b, const Vec<S>& nu, const Vec<S>& c_true,
                    Vec<S>& col_term) const {
    const Vec<S> c_grad = marginal == GradientMarginal::Target ? Vec<S>(DX2 * b) : c_true;
    const S tiny = std::numeric_limits<S>::min();
    for (Eigen::Index k = 0; k < nu.size(); ++k) {
      if (!layout.reachable[static_cast<size_t>(k)]) {
        col_term(k) = 0;
        continue;
      }
      col_term(k) = k_s * S(2) * alpha * c_grad(k);
      if (!balanced) col_term(k) += lambda_k * (std::log(std::max(nu(k), tiny)) - log_b(k));
    }
  }

  /// The first step size: 1 / eps (InverseEpsilon), else min(4 / range, 1 / (eps + kappa lambda))
  /// with range = max - min of smooth over the free entries, the cap alone when range <= 0 (no free
  /// entry, or a flat smooth).
  S first_step(StepRule rule, S range) const {
    if (rule == StepRule::InverseEpsilon) return S(1) / eps;
    const S cap = S(1) / (eps + lambda_k);
    return range > S(0) ? std::min(S(4) / range, cap) : cap;
  }
};

/// The low-rank solver without a stored log T (factored_plan.hpp), for checked inputs with
/// factors, lambda < infinity, tolerance 0 and no trace. Fills `result` (plan, terms, factored,
/// status, message) as solve_fsugw documents.
template <typename S>
void solve_factored(const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
                    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& D_X,
                    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& C,
                    const Eigen::Matrix<S, Eigen::Dynamic, 1>& a,
                    const Eigen::Matrix<S, Eigen::Dynamic, 1>& b, const FsugwOptions& options,
                    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>* initial_plan,
                    const LowRankFactors<S>& factors, const Layout& layout, FsugwResult<S>& result);

}  // namespace mamm::ot::detail
