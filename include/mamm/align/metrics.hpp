// Quality figures of an alignment (ALGORITHM.md §7).
#pragma once

#include <Eigen/Core>

namespace mamm::align {

struct Quality {
  double structure = 0;  ///< Pearson r of the upper triangles of D_X' and D_Y (1 = same structure)
  double spread = 0;     ///< mean D_X' / mean D_X (0 = frozen output)
  double fidelity = 0;   ///< mean nearest-original-patch distance / median original patch distance
  double static_frames = 0;  ///< fraction of near-still output frames minus the original's
  double jitter = 0;         ///< mean squared 2nd difference of the output / of the original
};

/// Figures for original X (#frames_x by C), output Xp (#frames_y by C) and control Y (#frames_y by
/// #dims), with unnormalised L2 patch distances of `patch` frames (circular for loops on the output
/// and control sides). threads: the patch distances on up to this many threads (the same figures
/// for any count, patch::distances); default 1.
Quality quality(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xp, const Eigen::MatrixXd& Y,
                int patch, bool loop, int threads = 1);

/// The original's side of quality(), computed once for many outputs of the same X and patch
/// (the studio scores every re-alignment against the same original).
struct QualityReference {
  Eigen::MatrixXd X;  ///< #frames_x by C
  int patch = 11;
  double mean_distance = 0;    ///< mean of D_X's upper triangle
  double median_distance = 0;  ///< median of it
  double still_threshold = 0;  ///< 0.1 x the median frame speed of X
  double still_fraction = 0;   ///< fraction of X's frames below it
  double jitter = 0;           ///< mean squared 2nd difference of X
  /// Filled only when X has fewer frames than channels (then it is smaller than X): the Gram
  /// matrix G = Xc Xc^T of X's centred frames (Xc = X minus its mean frame), #frames_x square,
  /// from which quality() takes every distance of a blended output (see there). Else empty.
  Eigen::MatrixXd gram;
};
/// Whether the report's distances of an output blended from X go through the blend weights and
/// X's Gram matrix (QualityReference::gram, AlignResult::output_weights): X has fewer frames than
/// channels, so #frames_x-long products are cheaper than C-long ones.
inline bool quality_through_weights(const Eigen::MatrixXd& X) { return X.rows() < X.cols(); }
QualityReference quality_reference(const Eigen::MatrixXd& X, int patch, int threads = 1);
/// quality(X, Xp, Y, ref.patch, loop) with X's figures taken from `ref`; the same numbers.
/// weights (optional): #frames_y by #frames_x blend weights with Xp = weights · X, every row
/// summing to 1 (align::AlignResult::output_weights). With them and ref.gram, the distances of
/// Xp's frames among themselves and to X's come from K = weights · G and K · weights^T
/// (#frames_x-long products instead of C-long ones: fewer flops whenever X has fewer frames than
/// channels), the same figures to rounding (within 1e-7 relative: equal patches, as hard keyframes
/// make, are at a distance of rounding noise either way). Without them, or when their shape
/// or row sums do not fit, the figures are computed from the frames.
Quality quality(const QualityReference& ref, const Eigen::MatrixXd& Xp, const Eigen::MatrixXd& Y,
                bool loop, int threads = 1, const Eigen::MatrixXd* weights = nullptr);

/// Dominant period in frames: the first autocorrelation peak of the mean-removed rows (summed over
/// channels) that reaches 0.7 of the highest peak; 0 when there is none.
double dominant_period(const Eigen::MatrixXd& X);

/// For each row of A, the index of the nearest row of B (Euclidean).
Eigen::VectorXi nearest_rows(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

}  // namespace mamm::align
