// The library schedule's candidate selection (docs/libraries.md, "The library schedule"): which
// frames of a large library the dense fast alignment gets to see. Pure: matrices in, frame
// ranges out.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/align/align_options.hpp"
#include "mamm/align/constraints.hpp"

namespace mamm::align {

/// How select_library works; the defaults are the measured ones (docs/libraries.md).
struct SelectOptions {
  /// Frames to keep, >= 2 patches. The selection stops adding members once it is reached, so it
  /// keeps at most budget + 2 (patch + widen) frames, plus what the keyframes need. Default: 4000.
  int budget = 4000;
  /// Library patches clustered: every stride-th patch start of each clip (its last start too),
  /// >= 1; raised so that at most `max_candidates` are clustered. Default: 4.
  int stride = 4;
  /// Most patches clustered, >= 1 (bounds the clustering's time and memory). Default: 50000.
  int max_candidates = 50000;
  /// Representatives (k-means++ from a fixed seed, then Lloyd rounds), >= 1, at most a quarter
  /// of the candidates (at least one). Default: 512.
  int clusters = 512;
  /// Lloyd rounds after the k-means++ start, >= 0. Default: 6.
  int kmeans_rounds = 6;
  /// Solves of the control's coarse patches against the representatives: the first GW-only, the
  /// others with the W cost of the representatives' blend, >= 1. Default: 3.
  int coarse_solves = 3;
  /// Frames of the control at the coarse solve (resampled; its own length when shorter), >= 2
  /// patches. Default: 450 (the pyramid's first stage of a 60 s control at 30 fps).
  int coarse_frames = 450;
  /// For each control row, its clusters taken largest-first until they hold this share of the
  /// row's mass, (0, 1]. Default: 0.9.
  double row_mass = 0.9;
  /// ... or until this many are taken, >= 1. Default: 8.
  int row_clusters = 8;
  /// Frames added each side of a member patch (within its clip), >= 0; -1: the patch size.
  /// Default: -1.
  int widen = -1;
  /// Threads for the clustering's distance products, 1 to 64 (the result is the same for any
  /// count). Default: 1.
  int threads = 1;
  /// Asked between the selection's passes (the principal coordinates, the k-means++ start, each
  /// Lloyd round, each coarse solve: at most about half a second apart at 100,000 frames); false
  /// cancels, and select_library throws SelectionCancelled. Empty: never cancelled.
  std::function<bool()> keep_going;

  /// Empty when every member is in range, else the messages joined by "; ".
  std::string validate(int patch) const;
};

/// select_library was cancelled by SelectOptions::keep_going.
class SelectionCancelled : public std::runtime_error {
 public:
  SelectionCancelled() : std::runtime_error("the library selection was cancelled") {}
};

/// Frames [first, first + frames) of the library X.
struct Segment {
  int first = 0;
  int frames = 0;
};

struct Selection {
  /// Ascending and disjoint; each lies inside one clip, has at least patch + 1 frames and no frame
  /// of a negative range.
  std::vector<Segment> segments;
  int frames = 0;      ///< the segments' total
  int candidates = 0;  ///< library patches clustered (0: the usable library fit the budget)
  int clusters = 0;    ///< representatives
  double seconds = 0.0;

  /// The segment holding frame f of X, or -1.
  int segment_of(int f) const;
};

/// The segments of the library X (#frames by C features; constraints.clips gives its clips, empty
/// for one) that the library schedule aligns `Y` (#frames_y by #dims) to under `options` (patch,
/// loop, pca_dims, alpha, lambda, epsilon, solver_iterations, normalize):
///  1. the usable frames: each clip minus the frames of constraints.negative, in pieces of at
///     least patch + 1 frames (shorter pieces are dropped); when they fit `select.budget`, all of
///     them are the selection (no clustering);
///  2. the candidates: patches of X in its first pca_dims principal coordinates at a stride in
///     each piece (never across a clip boundary or a negative range), clustered by k-means++
///     (Euclidean on the flattened patches, the patch distance of ALGORITHM.md §1);
///  3. the coarse solve: the control resampled to coarse_frames, its patches against the
///     representatives (D between centroids, the clusters' member shares as the column marginal
///     b) with ot::solve_fsugw, GW-only first;
///  4. the selection: hard and soft keyframes' patches (widened) first; then each row's largest
///     clusters score their plan mass, and clusters in score order add their members (nearest to
///     the centroid first), each widened by `widen` frames within its piece, in proportion to
///     their score, until the budget; runs shorter than patch + 1 frames are grown inside their
///     piece.
/// Deterministic: the same inputs give the same segments for any thread count. Throws
/// std::invalid_argument for invalid options or constraints, or an X without usable frames, and
/// SelectionCancelled when select.keep_going returns false.
Selection select_library(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                         const AlignOptions& options, const Constraints& constraints,
                         const SelectOptions& select = {});

}  // namespace mamm::align
