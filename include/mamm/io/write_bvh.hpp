// BVH writer: the subset that Blender and three.js read the same way.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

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
/// back. `threads` (1 or more) format the frame lines side by side; the text is the same for any
/// count.
std::string format_bvh(const motion::Motion& motion, int threads = 1);

/// A BVH written in pieces as its frames become known (mamm stream). The hierarchy is
/// format_bvh's for the first piece (its position channels decided from that piece's frames);
/// lines() gives each piece's frame lines, the Euler angles continuing from the previous piece's
/// last frame, so the lines of all pieces are those format_bvh writes for all frames at once
/// whenever it decides the same position channels (always for decoded alignments: their non-root
/// joints keep their OFFSET).
class BvhFrameWriter {
 public:
  /// `first`: at least the skeleton and fps of the motion (throws as format_bvh for the fps).
  explicit BvhFrameWriter(const motion::Motion& first);
  /// The hierarchy, "MOTION", "Frames: <frames>" and the Frame Time line.
  std::string header(int frames) const;
  /// The frame lines of the next piece (same skeleton; std::invalid_argument on another joint
  /// count).
  std::string lines(const motion::Motion& piece);

 private:
  std::vector<std::array<int, 3>> order_;
  std::vector<bool> positions_;
  std::vector<Eigen::Vector3d> prev_;
  std::string hierarchy_, frame_time_;
};

/// Writes format_bvh(motion) to `path` through a temporary file and a rename
/// (write_file_atomically), formatted on `threads` threads.
void write_bvh(const std::string& path, const motion::Motion& motion, int threads = 1);

}  // namespace mamm::io
