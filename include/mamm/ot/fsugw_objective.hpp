// The FSUGW objective of a given plan, and its gradient.
#pragma once

#include <Eigen/Core>
#include <mamm/ot/fsugw_options.hpp>
#include <mamm/ot/fsugw_result.hpp>

namespace mamm::ot {

/// Evaluates the terms and the objective F(T) of FsugwOptions for an arbitrary plan T >= 0 (the
/// row constraint is not imposed here), and optionally its gradient
///
///   dF/dT = kappa [alpha grad GW(T) + (1 - alpha) C + lambda log(T^T 1 / b)] + epsilon log T
///
/// (the lambda term is left out when lambda = +infinity). grad GW uses mu = T 1, nu = T^T 1 (the
/// exact gradient, whatever options.gradient_marginal says). Entries with T = 0 get -infinity
/// (the entropy's boundary), so compare gradients on positive entries only.
///
/// Inputs:
///   D_Y  #patches_y by #patches_y distances;  D_X  #patches_x by #patches_x distances
///   C    #patches_y by #patches_x linear cost, or empty (0 by 0) for no W term
///   b    #patches_x target column marginal (> 0 where T^T 1 > 0)
///   T    #patches_y by #patches_x plan
///   options  alpha, lambda, epsilon and scale_by_rows are used
/// Output:
///   gradient  if not null, resized to #patches_y by #patches_x and set to dF/dT
/// Returns the terms. Shapes are not checked.
template <typename Scalar>
FsugwTerms fsugw_objective(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& C,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& b,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T, const FsugwOptions& options,
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>* gradient = nullptr);

}  // namespace mamm::ot
