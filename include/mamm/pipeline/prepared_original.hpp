// The original motion as every front end aligns it: resampled to the working rate, its leading
// outlier frames (a T-pose) trimmed, cut to RunOptions::range, encoded to features, with one
// minimum-length rule.
#pragma once

#include <Eigen/Core>
#include <string>

#include "mamm/control/keyframes.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// The fewest frames either side of an alignment may have at the working rate: two patches
/// (patch + 1 frames), the shortest sequence whose patches have a distance structure.
int min_frames(int patch);

/// The original, ready to align.
struct PreparedOriginal {
  std::string name;          ///< the file (or "upload", "<array>") named in messages and reports
  int source_frames = 0;     ///< frames of the file as read
  double source_fps = 0.0;   ///< the file's own rate
  int trimmed = 0;           ///< leading frames dropped at the working rate (trim and range start)
  int trimmed_outliers = 0;  ///< of which leading outliers (RunOptions::trim)
  motion::Motion motion;     ///< at the working rate, trimmed and cut: what X encodes
  motion::FeatureLayout layout;  ///< with the up axis (RunOptions::up, else read from the file)
  Eigen::MatrixXd X;             ///< #frames by C features of `motion` (ALGORITHM.md §1)
  motion::Feet feet;  ///< the legs (motion::find_feet); none found: no foot lock, no foot skate
  double floor =
      0.0;  ///< the clip's floor height along the up axis (motion::floor_height), file units
  /// #frames by feet.contact_joints().size(): 1 where that joint is planted
  /// (motion::detect_contacts).
  Eigen::MatrixXd contacts;
  /// How high the clip keeps its moving feet (motion::swing_clearance): the foot lock lifts an
  /// output's swinging foot back to it. Empty without feet.
  motion::SwingClearance swing;

  int frames() const { return static_cast<int>(X.rows()); }
  /// How keyframe fields map onto X's frames (the output side is filled by the control).
  control::KeyframeTiming keyframe_timing(double fps) const;
};

/// Prepares `source` (any rate) under `options` (fps, trim, range; the patch of options.align sets
/// the minimum length). Throws io::IoError naming `name`: "NAME: too short: 5 frames at 30 fps
/// after trimming 1, need at least 12 (two patches of 11)", a skeleton that does not validate, a
/// range past the end, features that are not finite.
PreparedOriginal prepare_original(const motion::Motion& source, const RunOptions& options,
                                  const std::string& name);

}  // namespace mamm::pipeline
