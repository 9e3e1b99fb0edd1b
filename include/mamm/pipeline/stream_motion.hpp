// A stream's output frames as a user gets them (docs/streaming.md, "Foot lock"): each chunk of
// pulled features decoded, held to the pose speed limit and its planted feet locked, frame by
// frame, so a frame once made never changes. One class behind `mamm stream`'s lines, mamm.Stream's
// decode() and the studio's live mode.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "mamm/align/stream.hpp"
#include "mamm/motion/foot_lock.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/motion/pose_speed.hpp"
#include "mamm/motion/stream_decode.hpp"
#include "mamm/pipeline/prepared_original.hpp"

namespace mamm::pipeline {

/// Decodes consecutive chunks of a Stream's pulled features (motion::StreamDecoder), then, frame by
/// frame, the pose speed limit (motion::PoseSpeedLimiter, when speed_limit > 0) and the causal foot
/// lock on the frames' carried contact votes (motion::FootLockStream, when foot_lock is asked and
/// the original's legs were found). Holds copies of what it needs from the original.
class StreamMotion {
 public:
  /// speed_limit: RunOptions::speed_limit (0 = off), times the original's largest joint step.
  StreamMotion(const PreparedOriginal& original, double speed_limit, bool foot_lock);

  /// True when the feet are locked (foot_lock asked and the original's feet and contacts found).
  bool locking() const { return lock_.has_value(); }
  /// The contact columns a stream must carry for the lock: the original's #frames by
  /// Feet::contact_joints().size() contact weights (empty when not locking). Give them to
  /// align::Stream::carry (first, when other values are carried too) before the first push.
  const Eigen::MatrixXd& contacts() const { return contacts_; }

  /// The next #rows(features) frames, continuing the earlier chunks. votes: their carried contact
  /// columns (#rows(features) by contacts().cols(), clamped to [0, 1] here; ignored when not
  /// locking). blended, when given, receives the frames before the lock (decoded, speed-limited).
  /// Throws std::invalid_argument on a width that does not match.
  motion::Motion next(const Eigen::MatrixXd& features, const Eigen::MatrixXd& votes,
                      motion::Motion* blended = nullptr);

  int frames() const { return decoder_.frames(); }  ///< frames made so far

 private:
  motion::StreamDecoder decoder_;
  std::optional<motion::PoseSpeedLimiter> speed_;
  std::optional<motion::FootLockStream> lock_;
  Eigen::MatrixXd contacts_;
};

}  // namespace mamm::pipeline
