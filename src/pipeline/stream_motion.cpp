#include "mamm/pipeline/stream_motion.hpp"

#include <stdexcept>
#include <string>

namespace mamm::pipeline {

StreamMotion::StreamMotion(const PreparedOriginal& original, double speed_limit, bool foot_lock)
    : decoder_(original.layout, original.motion) {
  if (speed_limit > 0.0) speed_.emplace(speed_limit * original.largest_step, original.layout.up);
  if (foot_lock && original.feet.found() && original.contacts.rows() == original.frames()) {
    motion::FootLockOptions fl;
    fl.swing = original.swing;
    lock_.emplace(original.feet, original.layout.up, fl);
    contacts_ = original.contacts;
  }
}

motion::Motion StreamMotion::next(const Eigen::MatrixXd& features, const Eigen::MatrixXd& votes,
                                  motion::Motion* blended) {
  if (lock_ && (votes.rows() != features.rows() || votes.cols() != contacts_.cols())) {
    throw std::invalid_argument("StreamMotion: " + std::to_string(features.rows()) +
                                " frames need as many rows of " + std::to_string(contacts_.cols()) +
                                " contact votes, got " + std::to_string(votes.rows()) + " by " +
                                std::to_string(votes.cols()));
  }
  motion::Motion part = decoder_.decode(features);
  if (speed_) {
    for (int f = 0; f < part.frames(); ++f) speed_->next(part, f);
  }
  if (blended != nullptr) *blended = part;
  if (!lock_ || part.frames() == 0) return part;
  return lock_->lock(part, votes.cwiseMax(0.0).cwiseMin(1.0));
}

}  // namespace mamm::pipeline
