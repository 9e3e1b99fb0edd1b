// Sketched 2-D curves as control sequences (ALGORITHM.md §6).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "mamm/control/sequence.hpp"

namespace mamm::control {

/// One pen-down stroke: #points by 3 rows (x, y, t seconds). t is NaN for untimed points.
using Stroke = Eigen::Matrix<double, Eigen::Dynamic, 3>;

/// Settings of sketch_to_sequence.
struct SketchOptions {
  /// Output rate, frames per second, > 0. Default: 30.
  double fps = 30.0;
  /// Rate of untimed points (JSON or CSV without t): consecutive points are 1/point_rate seconds
  /// apart, > 0. Default: 30.
  double point_rate = 30.0;
  /// Duration of an SVG path, which has no timing: it is traversed at constant speed along its
  /// arc length in this many seconds, > 0. Default: 10.
  double svg_seconds = 10.0;
  /// Gaussian smoothing after resampling, in output frames (0 = none), >= 0. Default: 2.
  double sigma = 2.0;
  /// Empty when valid, else a message per bad member joined by "; ".
  std::string validate() const;
};

/// Strokes of a sketch file: JSON {"points": [[x, y, t?], ...]} or {"strokes": [[[x, y, t?], ...],
/// ...]} (t in seconds); CSV "x,y[,t]" rows with a blank line between strokes (a header line is
/// allowed); or an SVG file's first <path> (M L H V C Q Z, absolute or relative; each M starts a
/// stroke; curves are sampled at 16 points) or <polyline>. Throws io::IoError naming the file and
/// the line, field or path command.
std::vector<Stroke> read_sketch(const std::string& path);

/// Turns strokes into a control sequence: timed points keep their times; untimed ones are spaced
/// 1/point_rate apart (or, for `arc_length_timing`, at constant speed over svg_seconds); strokes
/// are joined in order — the pen-up gap lasts as long as the timestamps say (untimed: one point
/// interval), and across it the position moves in a straight line from the end of one stroke to
/// the start of the next. The curve is resampled at constant time intervals (1/fps, linear),
/// Gaussian-smoothed with sigma frames (edges: nearest), then centred on its mean and divided by
/// its largest distance from that centre, so position and scale on the canvas do not matter.
/// The result has kind "sketch", 2 dims, and records the normalisation in `offset`/`scale` so a
/// canvas point p maps to (p - offset) * scale.
Sequence sketch_to_sequence(const std::vector<Stroke>& strokes, const SketchOptions& options,
                            bool arc_length_timing = false, const std::string& name = "sketch");

/// read_sketch + sketch_to_sequence (SVG files use arc-length timing).
Sequence load_sketch(const std::string& path, const SketchOptions& options);

}  // namespace mamm::control
