// Quality figures of an alignment (ALGORITHM.md §7).
#pragma once

#include <Eigen/Core>

namespace mamm::align {

struct Quality {
  double structure = 0;  ///< Pearson r of the upper triangles of D_X' and D_Y (1 = same structure)
  double spread = 0;     ///< mean D_X' / mean D_X (0 = frozen output)
  double fidelity = 0;   ///< mean nearest-original-patch distance / median original patch distance
  double static_frames = 0;  ///< fraction of near-still output frames minus the original's
  double jitter = 0;     ///< mean squared 2nd difference of the output / of the original
};

/// Figures for original X (#frames_x by C), output Xp (#frames_y by C) and control Y (#frames_y by
/// #dims), with unnormalised L2 patch distances of `patch` frames (circular for loops on the output
/// and control sides).
Quality quality(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xp, const Eigen::MatrixXd& Y, int patch,
                bool loop);

/// Dominant period in frames: the first autocorrelation peak of the mean-removed rows (summed over
/// channels) that reaches 0.7 of the highest peak; 0 when there is none.
double dominant_period(const Eigen::MatrixXd& X);

/// For each row of A, the index of the nearest row of B (Euclidean).
Eigen::VectorXi nearest_rows(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

}  // namespace mamm::align
