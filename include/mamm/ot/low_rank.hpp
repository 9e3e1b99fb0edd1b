// Low-rank factorisations of distance matrices, for the GW gradient's D_Y T D_X product.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace mamm::ot {

/// D ~= U W with U #n by r and W r by #n: the best rank-r approximation of a symmetric matrix
/// found by a randomized range finder (Halko, Martinsson & Tropp 2011: r + 8 random probes, two
/// power iterations, then the eigendecomposition of the small projected matrix, keeping the r
/// eigenvalues of largest magnitude). Deterministic for a given seed. rank is clamped to #n.
/// threads: up to this many threads (1 to 64) for the products with D from #n = 512 on; the
/// factors are bit-identical for any count. Default 1.
template <typename Scalar>
void low_rank_symmetric(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D, int rank,
                        Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& U,
                        Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& W,
                        std::uint64_t seed = 12345, int threads = 1);

/// Factors of D_Y ~= U_Y W_Y and D_X ~= U_X W_X. With them, solve_fsugw computes
/// D_Y T D_X ~= U_Y ((W_Y T) U_X) W_X in O((r_Y + r_X) L_Y L_X) instead of O(L_Y^2 L_X + L_Y L_X^2)
/// (Scetbon, Peyré & Cuturi 2022). The (D .* D) terms of the gradient stay exact.
template <typename Scalar>
struct LowRankFactors {
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> U_Y,
      W_Y;  ///< #patches_y by r_Y, r_Y by #patches_y
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> U_X,
      W_X;  ///< #patches_x by r_X, r_X by #patches_x
};

}  // namespace mamm::ot
