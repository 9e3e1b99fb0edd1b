// Control sequences: what the aligner follows (ALGORITHM.md §6).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mamm::control {

/// A control sequence Y: #frames by #dims values sampled at `fps`.
struct Sequence {
  Eigen::MatrixXd values;           ///< #frames by #dims
  double fps = 30.0;                ///< frames per second
  double source_fps = 0.0;          ///< the rate the file was read at (0 = not from a file)
  std::string kind;                 ///< "wave", "labels", "motion", "matrix", ...
  std::vector<std::string> labels;  ///< labels only: the name of each one-hot dimension
  /// How raw control values map to `values` (sketches are centred and scaled): a raw sample v
  /// becomes (v - offset) * scale. Empty offset = identity. Soft keyframes given as raw values
  /// (a canvas point) go through the same map.
  Eigen::RowVectorXd offset;
  double scale = 1.0;
  /// What the reader noticed and accepted ("NAME:LINE: ..."), for the front end to show: a BVH
  /// control's frame lines past its 'Frames:' count (io::read_bvh's warnings).
  std::vector<std::string> warnings;

  int frames() const { return static_cast<int>(values.rows()); }
  int dims() const { return static_cast<int>(values.cols()); }
  double duration() const { return frames() > 1 ? (frames() - 1) / fps : 0.0; }
};

/// The sequence at another rate over the same duration (floor(duration·fps)+1 frames, a 1e-6
/// frame slack for rounding): linear interpolation, or nearest sample for labels (one-hot rows
/// stay one-hot).
Sequence resample(const Sequence& seq, double fps);

/// The sequence stretched to exactly `frames` frames (linear, nearest for labels); fps is kept.
Sequence stretch(const Sequence& seq, int frames);

}  // namespace mamm::control
