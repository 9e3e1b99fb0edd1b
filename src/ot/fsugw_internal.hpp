// Internal to ot/: what solve_fsugw.cpp and solve_factored.cpp share.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <mamm/ot/factored_plan.hpp>
#include <mamm/ot/fsugw_options.hpp>
#include <mamm/ot/fsugw_result.hpp>
#include <mamm/ot/low_rank.hpp>
#include <mamm/ot/plan_constraints.hpp>
#include <span>
#include <vector>

namespace mamm::ot::detail {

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

/// exp with exp(-inf) = 0 exactly: Eigen's vectorised exp clamps its argument (to about -709 in
/// double, -88 in float) and so returns a tiny denormal for -infinity, which would put mass on a
/// masked entry.
template <typename Derived>
auto exp_or_zero(const Eigen::ArrayBase<Derived>& x) {
  using S = typename Derived::Scalar;
  return (x == -std::numeric_limits<S>::infinity()).select(S(0), x.exp());
}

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
                    const LowRankFactors<S>& factors, const Layout& layout,
                    FsugwResult<S>& result);

}  // namespace mamm::ot::detail
