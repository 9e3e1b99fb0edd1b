// Motion: a skeleton plus, per frame, every joint's local translation and rotation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "mamm/motion/skeleton.hpp"

namespace mamm::motion {

/// A sampled animation. Frame f of joint j has a local translation (in the parent's frame, file
/// units) and a local rotation (the root's is global). A joint's translation is its OFFSET unless
/// the BVH gives it position channels, whose values then replace the OFFSET (Blender's convention;
/// three.js adds the OFFSET to them, see io/read_bvh.hpp), so the root's translation is its world
/// position.
struct Motion {
  Skeleton skeleton;
  double fps = 30.0;  ///< frames per second (1 / Frame Time)
  /// #frames by 3·#joints: local translation of joint j in columns 3j..3j+2.
  Eigen::MatrixXd translations;
  /// #frames·#joints local rotations, frame-major: rotations[f * #joints + j].
  std::vector<Eigen::Quaterniond> rotations;

  int frames() const { return static_cast<int>(translations.rows()); }
  int joints() const { return skeleton.size(); }
  double duration() const { return frames() > 1 ? (frames() - 1) / fps : 0.0; }
  Eigen::Vector3d translation(int f, int j) const {
    return translations.block<1, 3>(f, 3 * j).transpose();
  }
  const Eigen::Quaterniond& rotation(int f, int j) const {
    return rotations[static_cast<size_t>(f) * joints() + j];
  }
  Eigen::Quaterniond& rotation(int f, int j) {
    return rotations[static_cast<size_t>(f) * joints() + j];
  }
  /// Allocates #frames frames of rest pose (translation = OFFSET, rotation = identity).
  void resize(int frame_count);
};

}  // namespace mamm::motion
