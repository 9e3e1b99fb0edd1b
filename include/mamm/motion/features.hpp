// The frame feature encoding of ALGORITHM.md §1 and its decoding.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "mamm/motion/motion.hpp"

namespace mamm::motion {

/// What decoding needs besides the feature matrix.
struct FeatureLayout {
  std::vector<int> rotation_joints;  ///< joints that contribute a 3×3 block (those with rotation channels)
  double position_scale = 1.0;       ///< s = 1 / ceil(max |OFFSET|); V is stored times s
  Eigen::Vector3d start_position = Eigen::Vector3d::Zero();  ///< root translation of frame 0

  /// Feature width: 3 + 9 · #rotation_joints.
  int channels() const { return 3 + 9 * static_cast<int>(rotation_joints.size()); }
};

/// The layout of a motion: its rotation joints, scale and first root position.
FeatureLayout feature_layout(const Motion& motion);

/// #frames by (3 + 9·#rotation_joints) features: [V_t (3), R_t,j row-major (9) ...], where
/// V_t = s · (root_t − root_{t−1}) (V_0 = V_1; 0 for a one-frame motion) and R_t,j is joint j's
/// local rotation matrix (the root's is global). Rows are frames.
Eigen::MatrixXd encode(const Motion& motion, const FeatureLayout& layout);

/// Inverse of encode on the skeleton of `like` at its fps: each 3×3 block is projected to the
/// nearest rotation (blends are not orthonormal), root_0 = layout.start_position and
/// root_t = root_{t−1} + V_t / s. Joints other than the root keep their OFFSET as translation;
/// joints outside rotation_joints get the identity rotation.
Motion decode(const Eigen::MatrixXd& features, const FeatureLayout& layout, const Motion& like);

}  // namespace mamm::motion
