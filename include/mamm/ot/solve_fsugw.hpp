// Entropic fused semi-unbalanced Gromov-Wasserstein (FSUGW) by projected mirror descent.
#pragma once

#include <Eigen/Core>
#include <mamm/ot/fsugw_options.hpp>
#include <mamm/ot/fsugw_result.hpp>
#include <mamm/ot/low_rank.hpp>
#include <mamm/ot/plan_constraints.hpp>
#include <span>

namespace mamm::ot {

/// Solves min_T F(T) subject to T >= 0, T 1 = a (F as documented on FsugwOptions: alpha GW +
/// (1 - alpha) <C, T> + lambda KL(T^T 1 || b), scaled by kappa, minus epsilon H(T)) by projected
/// mirror descent in the log domain (ALGORITHM.md §3):
///
///   log T <- (1 - s epsilon) log T - s smooth,  smooth = kappa [alpha grad GW + (1 - alpha) C
///            + lambda log(T^T 1 / b)],  then log T <- log T - logsumexp_row(log T) + log a
///
/// (the balanced path, lambda = +infinity, replaces the row projection by a log-domain Sinkhorn
/// projection onto both marginals and drops the KL term). Pure: no I/O, no globals, no printing;
/// every problem is reported through the result's status and message, never an assert.
///
/// Inputs:
///   D_Y  #patches_y by #patches_y symmetric, nonnegative, finite distances between control patches
///   D_X  #patches_x by #patches_x symmetric, nonnegative, finite distances between original
///   patches C    #patches_y by #patches_x finite linear (Wasserstein) cost; may be empty (0 by 0)
///   when
///        options.alpha = 1 (no W term)
///   a    #patches_y positive row marginal (hard), usually 1 / #patches_y
///   b    #patches_x nonnegative column marginal (soft, KL), usually 1 / #patches_x; positive on
///        every column a plan entry can reach; balanced path: sum(b) = sum(a)
///   options  see FsugwOptions (validated first)
///   initial_plan  optional #patches_y by #patches_x nonnegative start (warm start); it is masked
///        and projected onto the rows first. Zero entries stay zero unless s epsilon = 1. Default:
///        a b^T / sum(b) (re-initialised on every call).
///   mask  optional #patches_y by #patches_x PlanMask; entries that are 0 are kept at zero.
///   fixed_rows  hard keyframes: each listed row is a[row] times one-hot(column) in every
///        iteration; rows must be distinct and the column not masked for that row.
///   factors  optional low-rank factors of D_Y and D_X (LowRankFactors): the GW product D_Y T D_X
///        is then computed from them, O((r_Y + r_X) L_Y L_X); everything else stays exact. U_Y
///        must be #patches_y by r_Y and W_Y r_Y by #patches_y, likewise U_X and W_X with
///        #patches_x; other shapes are InvalidInput.
/// Returns the #patches_y by #patches_x plan (rows = control/output patches) with its terms,
/// trace, status and message.
template <typename Scalar>
FsugwResult<Scalar> solve_fsugw(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& C,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& a,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& b, const FsugwOptions& options = {},
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>* initial_plan = nullptr,
    const PlanMask* mask = nullptr, std::span<const FixedRow> fixed_rows = {},
    const LowRankFactors<Scalar>* factors = nullptr);

}  // namespace mamm::ot
