// The pose speed limit: no output frame moves its joints faster than the original ever did.
//
// A blend can sweep through the original's poses faster than they were taken (a plan that
// compresses time for a few frames, or one that crosses from one part of the clip to another in a
// few frames): played, the character jerks, and ALGORITHM.md §7 counts a pop where the mean joint
// displacement of a frame exceeds 1.5x the original's largest. The limit runs forward over the
// frames and lets the pose fall behind the blend where it would move too fast: each frame's joint
// rotations are a slerp from the previous output frame's towards the blend's, and its root height
// a step from the previous one towards the blend's, by the largest fraction whose mean joint step
// stays within the limit (a blend crossing between parts of a climb taken at different heights
// raised the root faster than the climber ever rose); the root's ground-plane position and every
// other joint's local translation are kept as blended, and once the blend slows down the pose
// catches up with it. It is causal (a frame depends only on the frames before it), so a stream
// can run it too.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::motion {

/// Mean over joints of the distance between frames a and b of global positions `fk` (#frames by
/// 3·#joints, forward_kinematics), file units: the mean joint step that ALGORITHM.md §7's pops
/// measure.
double mean_joint_step(const Eigen::MatrixXd& fk, int a, int b);
/// The same between two rows of global positions (1 by 3·#joints each).
double mean_joint_step(const Eigen::Ref<const Eigen::RowVectorXd>& from,
                       const Eigen::Ref<const Eigen::RowVectorXd>& to);

/// The largest mean joint step between consecutive frames of `fk` (file units; 0 with fewer
/// than 2 frames), leaving out the steps into the frames `clip_first` lists (a library's clip
/// boundaries, which are no motion).
double largest_mean_step(const Eigen::MatrixXd& fk, const std::vector<int>& clip_first = {});

struct PoseSpeedResult {
  Motion motion;
  int limited_frames = 0;  ///< frames whose pose fell behind the blend
};

/// Limits `m` (an output as decoded) so that no frame's mean joint step from the previous frame
/// exceeds `limit` (file units; <= 0: no limit, `m` unchanged). `loop`: the output is a loop; the
/// step from its last frame into its first, carried on as playback does (seam_carry), is limited
/// too: the pass starts after the calmest frame and goes round until the frames repeat.
PoseSpeedResult limit_pose_speed(const Motion& m, double limit, const UpAxis& up, bool loop);

/// The causal form, one frame at a time, for a stream: the first frame passes unchanged, each
/// next one is limited against the last one returned.
class PoseSpeedLimiter {
 public:
  /// `limit` as for limit_pose_speed (<= 0: none); `up` says which translation is the height.
  PoseSpeedLimiter(double limit, const UpAxis& up) : limit_(limit), up_(up) {}
  /// Limits frame `f` of `m` in place against the previous frame given (the same skeleton).
  /// Returns whether it was limited.
  bool next(Motion& m, int f);

 private:
  double limit_;
  UpAxis up_;
  bool have_ = false;
  std::vector<Eigen::Quaterniond> rotations_;  ///< the last frame returned
  Eigen::RowVectorXd positions_;               ///< its global joint positions, 1 by 3·#joints
  // scratch kept between frames (no allocation per frame)
  std::vector<Eigen::Matrix3d> global_;
  std::vector<Eigen::Quaterniond> scratch_;
  Eigen::RowVectorXd pos_;
};

}  // namespace mamm::motion
