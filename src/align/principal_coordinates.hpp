// Internal to the align stage: a library's frames in their first principal coordinates, for the
// library schedule's selection (the same randomized range finder as align()'s fast schedule, so
// the selection clusters the coordinates the dense step then aligns in).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <random>

namespace mamm::align::detail {

/// Rows of X (#frames by C) in its first `dims` principal coordinates (centred); X centred when
/// it has no more than `dims` columns. A randomized range finder on the centred frames (dims + 8
/// probes from a fixed seed, two power iterations): Z = Q U S where B = Q^T Xc = U S V^T, so
/// Z = Xc V on the captured subspace. O(T C dims) time; two #frames by C matrices at its peak.
inline Eigen::MatrixXd principal_coordinates(const Eigen::MatrixXd& X, int dims) {
  const Eigen::MatrixXd centred = X.rowwise() - X.colwise().mean();
  if (X.cols() <= dims) return centred;
  const Eigen::Index probes = std::min<Eigen::Index>(dims + 8, std::min(X.rows(), X.cols()));
  std::mt19937_64 rng(2025);
  std::normal_distribution<double> g;
  Eigen::MatrixXd omega(X.cols(), probes);
  for (Eigen::Index j = 0; j < probes; ++j) {
    for (Eigen::Index i = 0; i < X.cols(); ++i) omega(i, j) = g(rng);
  }
  auto orthonormal = [&](const Eigen::MatrixXd& Y) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(Y);
    Eigen::MatrixXd q = Eigen::MatrixXd::Identity(Y.rows(), Y.cols());
    qr.householderQ().applyThisOnTheLeft(q);
    return q;
  };
  Eigen::MatrixXd Q = orthonormal(centred * omega);
  for (int it = 0; it < 2; ++it) Q = orthonormal(centred * (centred.transpose() * Q));
  const Eigen::MatrixXd B = Q.transpose() * centred;                      // probes x C
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(B * B.transpose());  // U S^2 U^T, ascending
  const Eigen::Index d = std::min<Eigen::Index>(dims, probes);
  const Eigen::MatrixXd U = eig.eigenvectors().rightCols(d).rowwise().reverse();
  const Eigen::VectorXd sigma = eig.eigenvalues().tail(d).reverse().cwiseMax(0.0).cwiseSqrt();
  return Q * U * sigma.asDiagonal();
}

}  // namespace mamm::align::detail
