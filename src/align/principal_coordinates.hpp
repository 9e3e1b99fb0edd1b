// Internal to the align stage: the principal axes of a library's frames, for the library
// schedule's selection (the randomized range finder of align()'s fast schedule, fitted on a
// sample of frames so that every frame is then projected without a centred copy of the library).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <random>

namespace mamm::align::detail {

/// The first `dims` principal axes of the rows of S (#samples by C) and their mean, by the same
/// range finder: V (C by d, orthonormal columns, largest variance first) with
/// principal_coordinates(S, dims) = (S - mean) V on the captured subspace. With no more than
/// `dims` columns, V is the identity (the coordinates are the centred rows).
inline Eigen::MatrixXd principal_axes(const Eigen::MatrixXd& S, int dims,
                                      Eigen::RowVectorXd& mean) {
  mean = S.colwise().mean();
  if (S.cols() <= dims) return Eigen::MatrixXd::Identity(S.cols(), S.cols());
  const Eigen::MatrixXd centred = S.rowwise() - mean;
  const Eigen::Index probes = std::min<Eigen::Index>(dims + 8, std::min(S.rows(), S.cols()));
  std::mt19937_64 rng(2025);
  std::normal_distribution<double> g;
  Eigen::MatrixXd omega(S.cols(), probes);
  for (Eigen::Index j = 0; j < probes; ++j) {
    for (Eigen::Index i = 0; i < S.cols(); ++i) omega(i, j) = g(rng);
  }
  auto orthonormal = [&](const Eigen::MatrixXd& Y) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(Y);
    Eigen::MatrixXd q = Eigen::MatrixXd::Identity(Y.rows(), Y.cols());
    qr.householderQ().applyThisOnTheLeft(q);
    return q;
  };
  Eigen::MatrixXd Q = orthonormal(centred * omega);
  for (int it = 0; it < 2; ++it) Q = orthonormal(centred * (centred.transpose() * Q));
  const Eigen::MatrixXd B = Q.transpose() * centred;  // probes x C = U S V^T
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(B * B.transpose());
  const Eigen::Index d = std::min<Eigen::Index>(dims, probes);
  const Eigen::MatrixXd U = eig.eigenvectors().rightCols(d).rowwise().reverse();
  const Eigen::VectorXd sigma = eig.eigenvalues().tail(d).reverse().cwiseMax(0.0).cwiseSqrt();
  Eigen::VectorXd inv(d);
  for (Eigen::Index i = 0; i < d; ++i) inv[i] = sigma[i] > 0.0 ? 1.0 / sigma[i] : 0.0;
  return B.transpose() * U * inv.asDiagonal();  // V = B^T U S^-1
}

}  // namespace mamm::align::detail
