// Temporal patches of a sequence (ALGORITHM.md §1): extraction, patch distances through the
// frame-distance identity, and blending of a plan's patches back into frames.
#pragma once

#include <Eigen/Core>

namespace mamm::patch {

/// How a sequence of frames is cut into patches of `size` consecutive frames, stride 1.
/// Linear: patch i covers frames i .. i+size-1, so there are #frames - size + 1 patches.
/// Circular (loops): one patch centred on each frame, patch i covers frames
/// (i - size/2 + t) mod #frames for t = 0 .. size-1, so there are #frames patches.
struct PatchSpec {
  int size = 11;          ///< frames per patch, >= 1. Default: 11.
  bool circular = false;  ///< wrap around the ends (loops). Default: false.

  /// Number of patches of a sequence of `frames` frames (0 if it is shorter than a linear patch).
  int count(int frames) const {
    return circular ? frames : (frames >= size ? frames - size + 1 : 0);
  }
  /// First frame of patch i (may be negative or wrap for circular specs; see frame()).
  int first(int i) const { return circular ? i - size / 2 : i; }
  /// Frame index of the t-th frame of patch i in a sequence of `frames` frames.
  int frame(int i, int t, int frames) const {
    const int f = first(i) + t;
    return circular ? ((f % frames) + frames) % frames : f;
  }
  /// Index of the patch whose centre is frame f (clamped to the valid range for linear specs).
  int patch_at(int f, int frames) const;
};

/// #patches by size·#channels matrix of flattened patches (frame-major: frame 0's channels,
/// then frame 1's, ...). X is #frames by #channels.
Eigen::MatrixXd extract(const Eigen::MatrixXd& X, const PatchSpec& spec);

/// #rows(A) by #rows(B) squared Euclidean distances between the rows of A and of B.
Eigen::MatrixXd squared_frame_distances(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

/// #patches(A) by #patches(B) plain (not squared) L2 distances between flattened patches,
/// computed from one frame-level squared distance matrix summed along diagonals:
/// |patch_i - patch_k|^2 = sum_t |a_{i+t} - b_{k+t}|^2. A is #frames_a by C, B #frames_b by C.
/// Both specs must have the same size. When `same` is true (B is A with the same spec) the result
/// is exactly symmetric with a zero diagonal. threads: by chunks of 128 columns on up to this
/// many threads from 2^15 entries (the same bits for any count); default 1.
Eigen::MatrixXd distances(const Eigen::MatrixXd& A, const PatchSpec& spec_a,
                          const Eigen::MatrixXd& B, const PatchSpec& spec_b, bool same = false,
                          int threads = 1);

/// scale times distances(A, spec_a, B, spec_b) in single precision (the fast schedule's W cost):
/// the frames rounded to float once, the squared frame distances summed from their differences
/// (not |a|^2 + |b|^2 - 2 a.b: no cancellation for near frames), then their sums along the
/// patch diagonals, the square root and the scale, all in float.
/// Computed by chunks of 128 columns on up to `threads` threads (the same result for any count;
/// one thread below 2^15 entries).
Eigen::MatrixXf scaled_distances_f(const Eigen::MatrixXd& A, const PatchSpec& spec_a,
                                   const Eigen::MatrixXd& B, const PatchSpec& spec_b, double scale,
                                   int threads = 1);

/// Distances of A's patches among themselves (symmetric, zero diagonal), on up to `threads`
/// threads as distances().
inline Eigen::MatrixXd self_distances(const Eigen::MatrixXd& A, const PatchSpec& spec,
                                      int threads = 1) {
  return distances(A, spec, A, spec, true, threads);
}

/// Frames of the blend of a plan (ALGORITHM.md §4): each output patch i is sum_k W[i,k] patch_k
/// of X (W's rows are normalised to sum to 1 here; a zero row contributes nothing), then every
/// output frame is the mean of the output patches that cover it.
///   W  #patches_out by #patches_x plan (rows = output patches)
///   X  #frames_x by C original frames, cut with spec_x (linear)
///   frames_out  output length; spec_out gives its patches (circular for loops: the ends fold)
///   threads  up to this many threads, by fixed chunks of 128 frames (the same result for any
///            count); default 1
/// Returns #frames_out by C. Implemented as one frame-level weight matrix (p shifted adds of W)
/// times X: one GEMM instead of p.
Eigen::MatrixXd blend(const Eigen::MatrixXd& W, const Eigen::MatrixXd& X, const PatchSpec& spec_x,
                      int frames_out, const PatchSpec& spec_out, int threads = 1);

/// blend() in single precision (the fast schedule's rounds), by fixed chunks of 128 frames on up
/// to `threads` threads (the same result for any count).
Eigen::MatrixXf blend(const Eigen::MatrixXf& W, const Eigen::MatrixXf& X, const PatchSpec& spec_x,
                      int frames_out, const PatchSpec& spec_out, int threads = 1);

/// The #frames_out by #frames_x frame weight matrix F of blend(): blend(W, X, ...) = F · X, bit
/// for bit as blend_product(F, X). Each row sums to 1 (a convex blend), or is 0 for a frame no
/// patch covers. threads: by chunks of 128 frames (the same result for any count); default 1.
Eigen::MatrixXd blend_weights(const Eigen::MatrixXd& W, int frames_x, const PatchSpec& spec_x,
                              int frames_out, const PatchSpec& spec_out, int threads = 1);
/// blend_weights() in single precision.
Eigen::MatrixXf blend_weights(const Eigen::MatrixXf& W, int frames_x, const PatchSpec& spec_x,
                              int frames_out, const PatchSpec& spec_out, int threads = 1);
/// F · X (#frames_out by C) as blend() forms it, by fixed chunks of 128 output frames on up to
/// `threads` threads (the same result for any count).
Eigen::MatrixXd blend_product(const Eigen::MatrixXd& F, const Eigen::MatrixXd& X, int threads = 1);

/// distances() from the squared frame distances instead of the frames: d2 is #frames_a by
/// #frames_b with d2(f, g) = |a_f - b_g|^2 (>= 0); returns #patches(A) by #patches(B), the sums
/// of d2 along the patch diagonals (in order of t) and their square roots, as distances() forms
/// them from its own d2. For a caller that has the frames' Gram matrix rather than the frames
/// (align::quality with blend weights). threads: by chunks of 128 columns from 2^15 entries (the
/// same bits for any count); default 1.
Eigen::MatrixXd distances_from_squared(const Eigen::MatrixXd& d2, const PatchSpec& spec_a,
                                       const PatchSpec& spec_b, int threads = 1);

}  // namespace mamm::patch
