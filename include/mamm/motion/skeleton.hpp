// Skeleton: the joint hierarchy of a motion, as a BVH HIERARCHY section describes it.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace mamm::motion {

/// One BVH channel. Positions are in the file's length unit, rotations in degrees.
enum class Channel { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

/// The BVH keyword of a channel ("Xposition", ..., "Zrotation").
const char* channel_name(Channel c);
/// True for Xrotation, Yrotation, Zrotation.
bool is_rotation(Channel c);
/// Axis index of a channel: 0 = X, 1 = Y, 2 = Z.
int channel_axis(Channel c);

struct Joint {
  std::string name;  ///< as written after ROOT / JOINT (may contain spaces)
  int parent = -1;   ///< index of the parent joint, -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< OFFSET, in the parent's frame (file units)
  std::vector<Channel> channels;            ///< CHANNELS, in the order of the file's frame lines
  std::optional<Eigen::Vector3d> end_site;  ///< OFFSET of an "End Site" child, if any

  bool has_rotation() const;
  bool has_position() const;
  /// Rotation axes (0 = X, 1 = Y, 2 = Z) in the order the CHANNELS line lists them: the intrinsic
  /// order, so the local rotation is R = R_axes[0] * R_axes[1] * R_axes[2]. 0 to 3 entries.
  std::vector<int> rotation_axes() const;
};

/// Joints in file order (depth first); a parent always precedes its children. Joint 0 is the root.
struct Skeleton {
  std::vector<Joint> joints;

  int size() const { return static_cast<int>(joints.size()); }
  /// Number of values on one frame line (sum of every joint's channels).
  int channel_count() const;
  /// Joint index by exact name, or -1.
  int find(const std::string& name) const;
  /// Extent (largest axis-aligned size) of the rest pose, end sites included, in file units. Used
  /// as the "skeleton height" that position tolerances are relative to. Never below 1e-9.
  double rest_extent() const;
  /// Largest |OFFSET| over all joints and end sites (file units).
  double max_offset_length() const;
  /// Empty when valid, else a message naming the first broken rule (parents precede children,
  /// one root, no duplicate channels, finite offsets).
  std::string validate() const;
};

}  // namespace mamm::motion
