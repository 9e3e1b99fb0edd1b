// Shared helpers of the ot tests: realistic patch-distance matrices and the POT fixture reader.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mamm::ot::test {

/// A smooth, non-periodic `frames` by 3 signal: a few random sinusoids per channel plus a drift.
inline Eigen::MatrixXd smooth_signal(int frames, unsigned seed, double time_scale = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> freq(0.04, 0.15), phase(0.0, 6.283185307179586);
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(frames, 3);
  for (int c = 0; c < 3; ++c) {
    for (int h = 0; h < 3; ++h) {
      const double w = freq(rng), p = phase(rng), amp = 1.0 / (1.0 + h);
      for (int t = 0; t < frames; ++t) s(t, c) += amp * std::sin(w * t / time_scale + p);
    }
    for (int t = 0; t < frames; ++t) s(t, c) += 1.5 * (t / time_scale) / frames;
  }
  return s;
}

/// Sliding windows of p frames, stride 1, flattened frame-major: (frames - p + 1) by p*dims.
inline Eigen::MatrixXd patches(const Eigen::MatrixXd& s, int p) {
  const Eigen::Index n = s.rows() - p + 1, d = s.cols();
  Eigen::MatrixXd out(n, p * d);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int t = 0; t < p; ++t) out.row(i).segment(t * d, d) = s.row(i + t);
  }
  return out;
}

/// Plain (not squared) L2 distances between the rows of A and of B.
inline Eigen::MatrixXd cdist(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  Eigen::MatrixXd D(A.rows(), B.rows());
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (Eigen::Index j = 0; j < B.rows(); ++j) D(i, j) = (A.row(i) - B.row(j)).norm();
  }
  return D;
}

/// Patch distances normalised by their max (ALGORITHM.md §1).
inline Eigen::MatrixXd patch_distances(const Eigen::MatrixXd& P) {
  Eigen::MatrixXd D = cdist(P, P);
  return D / D.maxCoeff();
}

/// Distances between random points (n by dims standard normal), normalised by the max.
inline Eigen::MatrixXd random_distances(int n, int dims, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd P(n, dims);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dims; ++d) P(i, d) = g(rng);
  }
  Eigen::MatrixXd D = cdist(P, P);
  return D / D.maxCoeff();
}

/// Uniform positive random matrix in [lo, hi).
inline Eigen::MatrixXd random_matrix(int rows, int cols, unsigned seed, double lo = 0.0,
                                     double hi = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd M(rows, cols);
  for (int k = 0; k < cols; ++k) {
    for (int i = 0; i < rows; ++i) M(i, k) = u(rng);
  }
  return M;
}

/// Reads a fixture of tools/make_pot_fixtures.py: named blocks "<name> <rows> <cols>".
inline std::map<std::string, Eigen::MatrixXd> read_fixture(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open fixture " + path);
  std::map<std::string, Eigen::MatrixXd> blocks;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream head(line);
    std::string name;
    Eigen::Index rows = 0, cols = 0;
    head >> name >> rows >> cols;
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (Eigen::Index j = 0; j < cols; ++j) in >> m(i, j);
    }
    if (!in) throw std::runtime_error("bad block " + name + " in " + path);
    blocks[name] = m;
    std::getline(in, line);  // rest of the last row
  }
  return blocks;
}

}  // namespace mamm::ot::test
