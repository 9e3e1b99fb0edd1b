// Keyframe suggestions: where a plan is least certain, a soft keyframe helps most.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "mamm/align/align_options.hpp"

namespace mamm::pipeline {

/// A candidate soft keyframe.
struct Suggestion {
  int output_frame = 0;    ///< output frame (the centre of the plan row's patch)
  int original_frame = 0;  ///< working frame of the original the plan row favours most
  double entropy = 0.0;    ///< of the normalised plan row (nats)
};

/// Up to `count` output frames whose plan rows have the highest entropy, at least one patch
/// apart (ties: the earlier frame). plan is #patches_y by #patches_x (rows = output patches) of
/// sequences of frames_y and frames_x frames aligned under `options` (patch, loop).
std::vector<Suggestion> suggest_keyframes(const Eigen::MatrixXd& plan, int frames_y, int frames_x,
                                          const align::AlignOptions& options, int count = 3);

}  // namespace mamm::pipeline
