// Internal to the align stage: principal coordinates of the original's frames (align()'s fast
// schedule) and the principal axes of a library's frames for the library schedule's selection
// (the same randomized range finder, fitted on a sample of frames so that every frame is then
// projected without a centred copy of the library).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <random>

namespace mamm::align::detail {

/// The randomized range finder of the principal coordinates (dims + 8 probes from a fixed seed,
/// two power iterations) on centred rows Xc (#rows by C, C > dims): Q (#rows by p, orthonormal
/// columns), B = Q^T Xc (p by C), and B's d = min(dims, p) largest left singular vectors U (p by
/// d) and values sigma, largest first, so that B = U S V^T on the captured subspace.
struct RangeFinder {
  Eigen::MatrixXd Q, B, U;
  Eigen::VectorXd sigma;
};
inline RangeFinder range_finder(const Eigen::MatrixXd& centred, int dims) {
  RangeFinder r;
  const Eigen::Index probes =
      std::min<Eigen::Index>(dims + 8, std::min(centred.rows(), centred.cols()));
  std::mt19937_64 rng(2025);
  std::normal_distribution<double> g;
  Eigen::MatrixXd omega(centred.cols(), probes);
  for (Eigen::Index j = 0; j < probes; ++j) {
    for (Eigen::Index i = 0; i < centred.cols(); ++i) omega(i, j) = g(rng);
  }
  auto orthonormal = [&](const Eigen::MatrixXd& Y) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(Y);
    Eigen::MatrixXd q = Eigen::MatrixXd::Identity(Y.rows(), Y.cols());
    qr.householderQ().applyThisOnTheLeft(q);
    return q;
  };
  r.Q = orthonormal(centred * omega);
  for (int it = 0; it < 2; ++it) r.Q = orthonormal(centred * (centred.transpose() * r.Q));
  r.B = r.Q.transpose() * centred;  // probes x C
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(r.B *
                                                     r.B.transpose());  // U S^2 U^T, ascending
  const Eigen::Index d = std::min<Eigen::Index>(dims, probes);
  r.U = eig.eigenvectors().rightCols(d).rowwise().reverse();
  r.sigma = eig.eigenvalues().tail(d).reverse().cwiseMax(0.0).cwiseSqrt();
  return r;
}

/// Rows of X in its first `dims` principal coordinates (centred): Z = Q U S = Xc V on the
/// captured subspace (align()'s fast schedule). When X has no more than `dims` columns, X centred
/// (the distances are exactly X's). O(T C dims) instead of a C x C eigenproblem.
inline Eigen::MatrixXd principal_coordinates(const Eigen::MatrixXd& X, int dims) {
  const Eigen::MatrixXd centred = X.rowwise() - X.colwise().mean();
  if (X.cols() <= dims) return centred;
  const RangeFinder r = range_finder(centred, dims);
  return r.Q * r.U * r.sigma.asDiagonal();
}

/// The first `dims` principal axes of the rows of S (#samples by C) and their mean, by the same
/// range finder: V (C by d, orthonormal columns, largest variance first) with
/// principal_coordinates(S, dims) = (S - mean) V on the captured subspace. With no more than
/// `dims` columns, V is the identity (the coordinates are the centred rows).
inline Eigen::MatrixXd principal_axes(const Eigen::MatrixXd& S, int dims,
                                      Eigen::RowVectorXd& mean) {
  mean = S.colwise().mean();
  if (S.cols() <= dims) return Eigen::MatrixXd::Identity(S.cols(), S.cols());
  const RangeFinder r = range_finder(S.rowwise() - mean, dims);
  const Eigen::Index d = r.sigma.size();
  Eigen::VectorXd inv(d);
  for (Eigen::Index i = 0; i < d; ++i) inv[i] = r.sigma[i] > 0.0 ? 1.0 / r.sigma[i] : 0.0;
  return r.B.transpose() * r.U * inv.asDiagonal();  // V = B^T U S^-1
}

}  // namespace mamm::align::detail
