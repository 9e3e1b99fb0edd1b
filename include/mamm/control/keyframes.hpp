// The keyframes file of `mamm align --keyframes` (format in the README).
#pragma once

#include <string>

#include "mamm/align/constraints.hpp"

namespace mamm::control {

/// How the file's times map to the aligner's frames.
struct KeyframeTiming {
  double fps = 30.0;           ///< working rate: output/control frames and the resampled original
  double original_fps = 30.0;  ///< the original BVH's own rate ("frame" fields count its frames)
  int trimmed = 0;             ///< leading original frames dropped (at the working rate)
};

/// Reads {"soft": [...], "hard": [...], "negative": [...]}:
///   soft:     {"control_frame": F | "control_time": S | "control": [v, ...],
///              "frame": F | "time": S, "weight": W (default 1)}
///   hard:     {"control_frame": F | "control_time": S, "frame": F | "time": S}
///   negative: {"first": F, "last": F} | {"from_time": S, "to_time": S}
/// "frame"/"first"/"last" count the original file's frames, "time" its seconds; "control_frame"
/// counts output frames at the working rate, "control_time" its seconds. Throws io::IoError naming
/// the file and the field ("hard[1].frame: expected a whole number").
align::Constraints load_keyframes(const std::string& path, const KeyframeTiming& timing);

}  // namespace mamm::control
