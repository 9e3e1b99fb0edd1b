// BVH writer: the subset that Blender and three.js read the same way.
#pragma once

#include <string>

#include "mamm/motion/motion.hpp"

namespace mamm::io {

/// Position channels of a non-root joint are dropped when every frame's translation lies within
/// this fraction of the skeleton height (Skeleton::rest_extent) of the joint's OFFSET.
inline constexpr double kDropPositionTolerance = 1e-5;

/// BVH text for a motion, read alike by Blender (which replaces a joint's OFFSET by its position
/// channels) and three.js (which adds the OFFSET to them): one ROOT with OFFSET 0 0 0 and 6
/// channels (Xposition Yposition Zposition holding the root's world position, then its rotation
/// channels in its original order), 3 rotation channels on every other joint in its original order
/// (completed Z, Y, X where the original had fewer), End Sites kept, Frame Time in fixed notation
/// with 10 decimals (up to 13 below 1 ms, so at least 8 significant digits) and every value in
/// shortest round-trip form. A non-root joint whose translation is farther than
/// kDropPositionTolerance · rest_extent() from its OFFSET in some frame keeps 3 position channels
/// before its rotations, holding its whole translation, and OFFSET 0 0 0; the others keep their
/// OFFSET and rotations only. Euler angles are chosen continuous from frame to frame. Throws
/// std::invalid_argument when 1 / motion.fps is outside the Frame Time range parse_bvh reads
/// (kMinFrameTime to kMaxFrameTime, read_bvh.hpp), rather than write a file that cannot be read
/// back.
std::string format_bvh(const motion::Motion& motion);

/// Writes format_bvh(motion) to `path` through a temporary file and a rename
/// (write_file_atomically).
void write_bvh(const std::string& path, const motion::Motion& motion);

}  // namespace mamm::io
