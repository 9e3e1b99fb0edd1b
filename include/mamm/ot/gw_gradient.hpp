// Gradient of the square-loss Gromov-Wasserstein term, as two matrix products.
#pragma once

#include <Eigen/Core>

namespace mamm::ot {

/// Gradient of GW(T) = sum_{i,j,k,l} (D_Y[i,j] - D_X[k,l])^2 T[i,k] T[j,l] with respect to T:
///
///   2 [ (D_Y .* D_Y) mu 1^T + 1 ((D_X .* D_X) nu)^T - 2 D_Y T D_X ]
///
/// (ALGORITHM.md §2, Peyré et al. 2016 Prop. 1), costing O(L_Y^2 L_X + L_Y L_X^2) time and
/// O(L_Y L_X) extra memory; the 4-D tensor is never formed.
///
/// Inputs:
///   D_Y  #patches_y by #patches_y symmetric distances between control patches
///   D_X  #patches_x by #patches_x symmetric distances between original patches
///   T    #patches_y by #patches_x plan (rows = control patches)
///   mu   #patches_y row marginal to use (the exact gradient has mu = T 1)
///   nu   #patches_x column marginal to use (the exact gradient has nu = T^T 1; POT uses b)
/// Returns the #patches_y by #patches_x gradient. Shapes are not checked (the caller's job;
/// solve_fsugw checks them).
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> gw_gradient(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& mu,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& nu);

/// The exact gradient: as above with mu = T 1 and nu = T^T 1.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> gw_gradient(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T);

}  // namespace mamm::ot
