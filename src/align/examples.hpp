// Internal to the align stage: the soft keyframes' examples (ALGORITHM.md §5) appended to both
// sides' distance matrices, for align() and the streaming aligner alike.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace mamm::align {

/// The original side: D (l by l, already normalised) with one row and column per example, each
/// the row and column of its original patch `columns[e]`, and among the examples their patches'
/// distances. (l + ne) by (l + ne).
inline Eigen::MatrixXd with_example_columns(const Eigen::MatrixXd& D,
                                            const std::vector<int>& columns) {
  const Eigen::Index l = D.rows();
  const Eigen::Index ne = static_cast<Eigen::Index>(columns.size());
  Eigen::MatrixXd out(l + ne, l + ne);
  out.topLeftCorner(l, l) = D;
  for (Eigen::Index e = 0; e < ne; ++e) {
    const int c = columns[static_cast<size_t>(e)];
    out.block(0, l + e, l, 1) = D.col(c);
    out.block(l + e, 0, 1, l) = D.row(c);
    for (Eigen::Index f = 0; f < ne; ++f) out(l + e, l + f) = D(c, columns[static_cast<size_t>(f)]);
  }
  return out;
}

/// The control side: d (l by l, the control patches' distances, not normalised) divided by n,
/// with one row and column per example patch (examples: ne by p·dims, each a flattened control
/// patch), its distances to the control's patches (patches: l by p·dims) and to the other
/// examples, divided by n too. (l + ne) by (l + ne).
inline Eigen::MatrixXd with_example_patches(const Eigen::MatrixXd& d,
                                            const Eigen::MatrixXd& patches,
                                            const Eigen::MatrixXd& examples, double n) {
  const Eigen::Index l = d.rows(), ne = examples.rows();
  Eigen::MatrixXd out(l + ne, l + ne);
  out.topLeftCorner(l, l) = d / n;
  for (Eigen::Index e = 0; e < ne; ++e) {
    const Eigen::VectorXd to = (patches.rowwise() - examples.row(e)).rowwise().norm() / n;
    out.block(0, l + e, l, 1) = to;
    out.block(l + e, 0, 1, l) = to.transpose();
    for (Eigen::Index f = 0; f < ne; ++f)
      out(l + e, l + f) = (examples.row(e) - examples.row(f)).norm() / n;
  }
  return out;
}

}  // namespace mamm::align
