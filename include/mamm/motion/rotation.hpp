// Euler angles in a BVH joint's own channel order <-> rotations.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <span>

namespace mamm::motion {

/// Rotation from Euler angles in degrees, intrinsic in the listed order:
/// R = R_axes[0](deg[0]) * R_axes[1](deg[1]) * ... (axes: 0 = X, 1 = Y, 2 = Z; any count 0..n).
Eigen::Quaterniond euler_to_quaternion(std::span<const int> axes, std::span<const double> degrees);

/// Inverse of euler_to_quaternion for three distinct axes: angles in degrees with
/// R = R_a0(d0) R_a1(d1) R_a2(d2). Of the two solutions and their 360° shifts it returns the one
/// nearest to `previous` (pass the previous frame's angles to keep curves continuous for Blender).
Eigen::Vector3d quaternion_to_euler(const Eigen::Quaterniond& q, const std::array<int, 3>& axes,
                                    const Eigen::Vector3d& previous = Eigen::Vector3d::Zero());

/// Nearest rotation to a 3×3 matrix in the Frobenius norm (det = +1): the polar factor by Newton's
/// iteration, or by SVD for a matrix with det <= 0 or near-singular.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m);

}  // namespace mamm::motion
