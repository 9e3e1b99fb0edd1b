// Which world axis points up in a motion file (CMU files are Y-up, a Blender export is Z-up).
#pragma once

#include <Eigen/Core>

#include "mamm/motion/motion.hpp"

namespace mamm::motion {

/// A signed world axis.
struct UpAxis {
  int axis = 1;          ///< 0 = X, 1 = Y, 2 = Z
  bool positive = true;  ///< up is +axis (false: -axis)

  /// The unit vector of up.
  Eigen::Vector3d vector() const {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    v[axis] = positive ? 1.0 : -1.0;
    return v;
  }
};

/// The guess from global joint positions `fk` (#frames by 3·#joints, forward_kinematics): the axis
/// along which the body's extent is largest in the median frame; its sign is the side on which the
/// hips are above the ankles (median frame) when the legs are found (find_feet), else the side on
/// which the pelvis (the first joint with two or more children) is farther from the lowest joint.
UpAxis guess_up_axis(const Skeleton& skeleton, const Eigen::MatrixXd& fk);

/// guess_up_axis on the motion's own forward kinematics.
UpAxis guess_up_axis(const Motion& motion);

}  // namespace mamm::motion
