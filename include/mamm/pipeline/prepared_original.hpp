// The original motion as every front end aligns it: resampled to the working rate, its leading
// outlier frames (a T-pose) trimmed, cut to RunOptions::range, encoded to features, with one
// minimum-length rule.
#pragma once

#include <Eigen/Core>
#include <exception>
#include <string>
#include <vector>

#include "mamm/control/keyframes.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// The fewest frames either side of an alignment may have at the working rate: two patches
/// (patch + 1 frames), the shortest sequence whose patches have a distance structure.
int min_frames(int patch);

/// One clip of a library original: where its frames lie in PreparedOriginal::X and how they were
/// prepared.
struct OriginalClip {
  std::string name;          ///< the file (or "upload", "<array>") named in messages and reports
  int first = 0;             ///< its first frame in X (working rate)
  int frames = 0;            ///< its frames in X
  int source_frames = 0;     ///< frames of the file as read
  double source_fps = 0.0;   ///< the file's own rate
  int trimmed = 0;           ///< leading frames dropped at the working rate (trim and range start)
  int trimmed_outliers = 0;  ///< of which leading outliers
};

/// The original, ready to align: one clip, or a library of clips on one skeleton (prepare_library)
/// concatenated in X, `motion` and `contacts`. The scalar fields describe the first clip.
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
  /// The largest mean joint step between consecutive frames (motion::largest_mean_step, file
  /// units; a library's: the largest of its clips'): the output's pose speed limit is
  /// RunOptions::speed_limit times it.
  double largest_step = 0.0;
  /// The clips in X's order, one for a single original; their frames sum to frames().
  std::vector<OriginalClip> clips;

  int frames() const { return static_cast<int>(X.rows()); }
  /// True for an original of several clips.
  bool library() const { return clips.size() > 1; }
  /// The clips' frame counts (align::Constraints::clips); empty for a single clip.
  std::vector<int> clip_frames() const;
  /// The clip holding frame f of X (0 for a single clip).
  int clip_of(int f) const;
  /// How keyframe fields map onto X's frames (the output side is filled by the control).
  control::KeyframeTiming keyframe_timing(double fps) const;
};

/// Prepares `source` (any rate) under `options` (fps, trim, range; the patch of options.align sets
/// the minimum length). Throws io::IoError naming `name`: "NAME: too short: 5 frames at 30 fps
/// after trimming 1, need at least 12 (two patches of 11)", a skeleton that does not validate, a
/// range past the end, features that are not finite.
PreparedOriginal prepare_original(const motion::Motion& source, const RunOptions& options,
                                  const std::string& name);

/// The first difference between two skeletons that would stop them sharing one feature layout,
/// else empty: "joint 12 is 'LeftHand' in FIRST, 'LeftWrist' here", "joint 3 'LeftUpLeg' has
/// channels Zrotation Xrotation Yrotation in FIRST, Xrotation Yrotation Zrotation here", a
/// different parent or joint count. OFFSETs may differ (the output uses the first clip's).
std::string skeleton_difference(const motion::Skeleton& first, const std::string& first_name,
                                const motion::Skeleton& other);

/// The motion files a list of paths names: a folder as every regular `.bvh` inside it (not its
/// subfolders; the extension in any case), sorted by name (byte order); any other path as given
/// (reading it reports a missing file). Throws io::IoError naming a folder with no `.bvh` file.
std::vector<std::string> expand_motion_paths(const std::vector<std::string>& paths);

/// A library original: every source prepared on its own as prepare_original does (resampled,
/// trimmed, encoded with its own start heading and position, its own contacts), all with the
/// first clip's up axis and forward axis, then concatenated in the given order. One source gives
/// exactly prepare_original's result. Throws io::IoError naming the first file whose skeleton
/// differs from the first's (skeleton_difference), a clip that is too short (as prepare_original),
/// options.range with more than one clip (a range names one file's seconds), or no sources.
PreparedOriginal prepare_library(const std::vector<motion::Motion>& sources,
                                 const std::vector<std::string>& names, const RunOptions& options);

/// prepare_library one clip at a time, so that a front end reading files holds one file's text
/// and one parsed source at once, never the whole library's: read a file, add() it (prepared at
/// once, the source may then be dropped), read the next; finish() concatenates. The result and
/// the errors are prepare_library's, in its order: a range with several clips and a skeleton
/// that differs from the first are thrown by the add() of the clip they name; an error preparing
/// a clip (too short, ...) is kept while the later clips' skeletons are still checked (they are
/// no longer prepared), and thrown by finish().
class LibraryBuilder {
 public:
  /// `clips`: how many add() calls will follow (at least one).
  LibraryBuilder(const RunOptions& options, size_t clips);
  /// Prepares `source` as clip number added() of the library, named `name`.
  void add(const motion::Motion& source, const std::string& name);
  /// The clips added so far.
  size_t added() const { return added_; }
  /// The library; throws the first clip's preparation error, or std::logic_error unless exactly
  /// `clips` were added.
  PreparedOriginal finish();

 private:
  RunOptions options_;
  size_t expected_;
  size_t added_ = 0;
  motion::Skeleton first_skeleton_;
  std::string first_name_;
  std::exception_ptr failed_;  ///< the first error preparing a clip
  std::vector<PreparedOriginal> clips_;
};

}  // namespace mamm::pipeline
