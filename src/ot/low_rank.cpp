#include "mamm/ot/low_rank.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include "parallel/workers.hpp"

namespace mamm::ot {

template <typename S>
void low_rank_symmetric(const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& D, int rank,
                        Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& U,
                        Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& W, std::uint64_t seed,
                        int threads) {
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const Eigen::Index n = D.rows();
  // D M by fixed blocks of 128 rows (D symmetric: a block of rows is a block of columns
  // transposed, read contiguously), on the pool's threads when D is large: the same sums for any
  // thread count.
  constexpr Eigen::Index kRows = 128;
  const int blocks = static_cast<int>((n + kRows - 1) / kRows);
  parallel::Lease lease(n >= 512 ? std::clamp(threads, 1, 64) : 1);
  auto times_d = [&](const Mat& M) {
    Mat P(n, M.cols());
    lease.workers().run(blocks, [&](int b, int) {
      const Eigen::Index r0 = b * kRows, h = std::min(kRows, n - r0);
      P.middleRows(r0, h).noalias() = D.middleCols(r0, h).transpose() * M;
    });
    return P;
  };
  const Eigen::Index r = std::clamp<Eigen::Index>(rank, 1, n);
  const Eigen::Index probes = std::min<Eigen::Index>(n, r + 8);
  // Gaussian probes from a fixed-seed generator (the same bits on every run and thread count).
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  Mat omega(n, probes);
  for (Eigen::Index j = 0; j < probes; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) omega(i, j) = static_cast<S>(g(rng));
  }
  auto orthonormal = [&](const Mat& Y) {
    Eigen::HouseholderQR<Mat> qr(Y);
    Mat q = Mat::Identity(n, probes);
    qr.householderQ().applyThisOnTheLeft(q);  // the thin Q, without forming the n x n one
    return q;
  };
  Mat Q = orthonormal(times_d(omega));
  for (int it = 0; it < 2; ++it) Q = orthonormal(times_d(times_d(Q)));  // D symmetric: (D D^T)^q D
  const Mat B = times_d(Q).transpose() * Q;                             // Q^T D Q
  Eigen::SelfAdjointEigenSolver<Mat> eig(0.5 * (B + B.transpose()));
  // The r eigenvalues of largest magnitude (distance matrices are indefinite).
  std::vector<Eigen::Index> order(static_cast<size_t>(probes));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index x, Eigen::Index y) {
    return std::abs(eig.eigenvalues()(x)) > std::abs(eig.eigenvalues()(y));
  });
  Mat V(probes, r);
  Eigen::Matrix<S, Eigen::Dynamic, 1> lambda(r);
  for (Eigen::Index j = 0; j < r; ++j) {
    V.col(j) = eig.eigenvectors().col(order[static_cast<size_t>(j)]);
    lambda(j) = eig.eigenvalues()(order[static_cast<size_t>(j)]);
  }
  const Mat QV = Q * V;
  U = QV * lambda.asDiagonal();
  W = QV.transpose();
}

template void low_rank_symmetric<float>(const Eigen::MatrixXf&, int, Eigen::MatrixXf&,
                                        Eigen::MatrixXf&, std::uint64_t, int);
template void low_rank_symmetric<double>(const Eigen::MatrixXd&, int, Eigen::MatrixXd&,
                                         Eigen::MatrixXd&, std::uint64_t, int);

}  // namespace mamm::ot
