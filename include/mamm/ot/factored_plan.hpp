// A transport plan kept in the factored form of the low-rank solver, and the plan it stands for
// under a new linear cost (the fast schedule's reuse rounds).
#pragma once

#include <Eigen/Core>
#include <mamm/ot/plan_constraints.hpp>
#include <span>

namespace mamm::ot {

/// With low-rank factors (D_X ~= U_X W_X) and no trace, solve_fsugw never stores log T: every
/// mirror step adds to log T only a column vector, a rank-r_X matrix (the GW gradient's
/// U_Y (W_Y T U_X) W_X), a multiple of C and a row vector, and the row projection removes every
/// row vector again. So after any number of iterations, for the entries the mask allows,
///
///   T[i,k] = a[i] exp(z[i,k]) / sum_l exp(z[i,l]),
///   z = 1 g^T + A W_X + beta C + gamma log(initial_plan)
///
/// (the last term only for a warm start, and only while gamma > 0). This struct holds g, A, beta
/// and gamma; the solver returns it in FsugwResult::factored.
template <typename Scalar>
struct FactoredPlan {
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> g;               ///< #patches_x column terms
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> A;  ///< #patches_y by r_X
  Scalar beta = 0;   ///< coefficient of C (-s kappa (1 - alpha) sum_t (1 - s eps)^t)
  Scalar gamma = 0;  ///< coefficient of log(initial_plan): (1 - s eps)^iterations, or 0

  [[nodiscard]] bool empty() const { return g.size() == 0; }
};

/// The plan a FactoredPlan stands for with the linear cost `C` in place of the one it was solved
/// with: T = a exp(z) / rowsum with z as above. This is exactly the solved plan corrected for the
/// change of the cost, log T <- log T - |beta| (C - C_old) then projected onto the rows.
///
///   factored      from solve_fsugw (not empty)
///   W_X           r_X by #patches_x, the factor the solve used
///   C             #patches_y by #patches_x (may be empty when beta = 0)
///   a             #patches_y row marginal
///   initial_plan  the warm start the solve used (needed when gamma > 0), else null
///   mask, fixed_rows  as for solve_fsugw
///   threads       as FsugwOptions::threads (the plan is the same for any count)
/// Returns the #patches_y by #patches_x plan (rows sum to a; masked entries exactly 0; fixed rows
/// one-hot), or an empty matrix when a shape does not fit or a row has no finite entry.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> plan_from_factors(
    const FactoredPlan<Scalar>& factored,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& W_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& C,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& a,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>* initial_plan = nullptr,
    const PlanMask* mask = nullptr, std::span<const FixedRow> fixed_rows = {}, int threads = 1);

}  // namespace mamm::ot
