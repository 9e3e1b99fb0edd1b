// BVH reader.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "mamm/motion/motion.hpp"

namespace mamm::io {

/// The Frame Time the reader accepts, in seconds per frame, both ends included: 1,000,000 fps down
/// to one frame an hour. format_bvh writes every rate in this range so that it reads back.
inline constexpr double kMinFrameTime = 1e-6;
inline constexpr double kMaxFrameTime = 3600.0;

/// Limits on what a header may make the reader allocate.
struct BvhLimits {
  int max_joints = 10000;           ///< ROOT + JOINT entries allowed (default 10000)
  long long max_frames = 10000000;  ///< frame lines allowed (default 10,000,000)
};

/// Parses BVH text. `name` is used in error messages (usually the file path).
/// Every joint's own CHANNELS line drives the frame layout: 0 to 6 channels in any order, position
/// channels on any joint, End Site blocks, names with spaces/colons/dots, tabs or spaces, LF, CRLF
/// or CR line endings. Frame Time must lie in [kMinFrameTime, kMaxFrameTime]; one within 0.01 % of
/// 1/N for a whole N is read as N fps (exporters round it: ".0083333"). Rotations are intrinsic in
/// the order the CHANNELS line lists them (Blender's and three.js' convention). A joint's position
/// channels replace its OFFSET for that frame, as Blender's importer does; three.js' BVHLoader
/// adds the OFFSET to them instead, so the two clients agree only on files whose joints with
/// position channels have OFFSET 0 0 0, which is what format_bvh writes.
/// Frame lines beyond the count 'Frames:' declares are ignored, as three.js' BVHLoader ignores
/// them, and reported in `warnings` (when given) as one line "NAME:LINE: ..." naming the first
/// line left out; fewer frame lines than declared is an error. Throws IoError ("NAME:LINE: what was
/// expected") on malformed input, the first in the file's order; never allocates from an unchecked
/// header number. threads: the frame lines' numbers by fixed chunks of 64 frames on up to this many
/// threads (1 to 64) from 2^15 values; the motion is the same for any count. Default 1.
motion::Motion parse_bvh(std::string_view text, const std::string& name,
                         const BvhLimits& limits = {}, std::vector<std::string>* warnings = nullptr,
                         int threads = 1);

/// Reads and parses a BVH file (see parse_bvh; warnings name the file by `path`).
motion::Motion read_bvh(const std::string& path, const BvhLimits& limits = {},
                        std::vector<std::string>* warnings = nullptr, int threads = 1);

}  // namespace mamm::io
