// Square-loss Gromov-Wasserstein value of a plan.
#pragma once

#include <Eigen/Core>

namespace mamm::ot {

/// GW(T) = sum_{i,j,k,l} (D_Y[i,j] - D_X[k,l])^2 T[i,k] T[j,l]
///       = mu^T (D_Y .* D_Y) mu + nu^T (D_X .* D_X) nu - 2 <T, D_Y T D_X>,  mu = T 1, nu = T^T 1,
/// in O(L_Y^2 L_X + L_Y L_X^2) time.
///
/// Inputs:
///   D_Y  #patches_y by #patches_y symmetric distances
///   D_X  #patches_x by #patches_x symmetric distances
///   T    #patches_y by #patches_x plan
/// Returns the value, accumulated in double (may be a rounding error below 0 for a perfect match).
template <typename Scalar>
double gw_loss(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
               const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
               const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T);

}  // namespace mamm::ot
