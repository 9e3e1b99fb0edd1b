// Internal to the align stage: the one normaliser of a patch-distance matrix, for align() and the
// streaming aligner (ALGORITHM.md §1: D = pdist / n, n the max, or the mean off-diagonal entry).
#pragma once

#include <Eigen/Core>

#include "mamm/align/align_options.hpp"

namespace mamm::align {

/// Normaliser of a square distance matrix D (zero diagonal): its max, or the mean of its
/// off-diagonal entries; 1 when that is not positive (a constant sequence).
inline double normaliser(const Eigen::MatrixXd& D, Normalization how) {
  double n = 0.0;
  if (how == Normalization::Max) {
    n = D.maxCoeff();
  } else if (D.rows() > 1) {
    n = D.sum() / static_cast<double>(D.rows() * (D.rows() - 1));  // zero diagonal
  }
  return n > 0.0 ? n : 1.0;
}

}  // namespace mamm::align
