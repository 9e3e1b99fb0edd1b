// The frame feature encoding of ALGORITHM.md §1 (the heading-invariant convention) and its
// decoding.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <vector>

#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::motion {

/// What decoding needs besides the feature matrix.
///
/// Feature columns of frame t (C = 4 + 9·#rotation_joints; s = position_scale; u = the up axis;
/// Y(ψ) the rotation by ψ about u; the root's global rotation q_t = Y(ψ_t)·P_t, ψ_t its heading
/// (the angle of its forward axis projected on the ground plane, see heading_of) and P_t its tilt
/// with the heading removed):
///   0      h_t = s · (root_t · u), the root's absolute height (file units times s)
///   1, 2   s · Y(ψ_{t−1})⁻¹ (root_t − root_{t−1}) on the ground plane: the displacement in the
///          previous frame's heading frame, along ground_axes() (forward-free: any fixed basis)
///   3      w · wrap(ψ_t − ψ_{t−1}), the heading change in radians times heading_weight
///   4 + 9r the 3×3 rotation of rotation_joints[r], row-major: P_t for the root, the local
///          rotation for every other joint
/// Frame 0's displacement and heading change repeat frame 1's (zero for a one-frame motion).
/// A walk north and a walk south are then the same patches, and blends can neither float nor
/// flip the character: height is absolute and headings are never blended, only their changes.
struct FeatureLayout {
  std::vector<int>
      rotation_joints;  ///< joints that contribute a 3×3 block (those with rotation channels)
  double position_scale = 1.0;  ///< s = 1 / ceil(max |OFFSET|)
  double heading_weight =
      30.0;   ///< w: heading change per frame in radians times this (ALGORITHM.md §1)
  UpAxis up;  ///< the world's up axis
  Eigen::Vector3d start_position = Eigen::Vector3d::Zero();  ///< root translation of frame 0
  double start_heading = 0.0;                                ///< ψ_0, radians
  /// The root's local axis (0 = X, 1 = Y, 2 = Z) whose ground projection is the heading: the one
  /// least aligned with up over the clip (a CMU root's Z; any horizontal body axis works).
  int forward_axis = 2;

  /// Feature width: 4 + 9 · #rotation_joints.
  int channels() const { return 4 + 9 * static_cast<int>(rotation_joints.size()); }
  /// The two world axes spanning the ground plane, in the order of columns 1 and 2.
  std::array<int, 2> ground_axes() const { return {(up.axis + 1) % 3, (up.axis + 2) % 3}; }
  /// Column of rotation block r's first entry.
  static int block(int r) { return 4 + 9 * r; }
};

/// The root heading ψ of a global rotation q: the angle about `up` of q's local axis
/// `forward_axis` projected on the ground plane, measured from ground_axes()[0] towards
/// up × ground_axes()[0] (radians, in (−π, π]). `fallback` when that axis is within about 17° of
/// vertical (the heading is then undefined; the caller passes the previous frame's).
double heading_of(const Eigen::Quaterniond& q, const UpAxis& up, int forward_axis,
                  double fallback = 0.0);

/// The layout of a motion: its rotation joints, scale, up axis (given, else guess_up_axis) and
/// first root position and heading.
FeatureLayout feature_layout(const Motion& motion, std::optional<UpAxis> up = std::nullopt);

/// #frames by layout.channels() features (rows are frames), as FeatureLayout describes them.
Eigen::MatrixXd encode(const Motion& motion, const FeatureLayout& layout);

/// How far blended rotation blocks were from rotations (a blend of rotations within about 90° of
/// each other is safe; ALGORITHM.md §1).
struct DecodeReport {
  /// Worst over frames and blocks of 2·acos(σ_min): the angle between two rotations whose even
  /// blend has that smallest singular value (0 for exact rotations), degrees.
  double worst_blend_degrees = 0.0;
  int worst_frame = -1;  ///< where (-1: no block)
  int worst_joint = -1;
};

/// Inverse of encode on the skeleton of `like` at its fps: each 3×3 block is projected to the
/// nearest rotation (det +1; blends are not orthonormal); the heading and the ground-plane
/// position are integrated from layout.start_heading and layout.start_position, the height is
/// written as given. Joints other than the root keep their OFFSET as translation; joints outside
/// rotation_joints get the identity rotation. `report`, when given, receives the blend check.
/// `threads` >= 1 fit the rotations of fixed 64-frame chunks side by side (the heading is
/// integrated first, in order): the output and the report are the same bits for any count.
Motion decode(const Eigen::MatrixXd& features, const FeatureLayout& layout, const Motion& like,
              DecodeReport* report = nullptr, int threads = 1);

}  // namespace mamm::motion
