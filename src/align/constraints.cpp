// Constraints::validate: the rules every keyframe must satisfy (constraints.hpp).
#include "mamm/align/constraints.hpp"

#include <cmath>
#include <string>

namespace mamm::align {

std::string Constraints::validate(int frames_x, int frames_y, int dims) const {
  auto in = [](int v, int n) { return v >= 0 && v < n; };
  // A control frame: within the control, or (its length not known) not negative.
  auto in_y = [&](int v) { return frames_y < 0 ? v >= 0 : in(v, frames_y); };
  auto control_frames = [&] {
    return frames_y < 0 ? std::string("the control's frames (0 or more)")
                        : "the control's frames 0.." + std::to_string(frames_y - 1);
  };
  for (size_t i = 0; i < soft.size(); ++i) {
    const SoftKeyframe& k = soft[i];
    const std::string name = "soft keyframe " + std::to_string(i + 1) + ": ";
    if (!in(k.frame, frames_x)) {
      return name + "frame " + std::to_string(k.frame) + " is outside the original's frames 0.." +
             std::to_string(frames_x - 1);
    }
    if (!(k.weight > 0.0) || !std::isfinite(k.weight)) return name + "weight must be > 0";
    if (k.control_frame >= 0) {
      if (!in_y(k.control_frame)) {
        return name + "control frame " + std::to_string(k.control_frame) + " is outside " +
               control_frames();
      }
    } else if (dims < 0) {
      if (k.control_value.size() == 0 || !k.control_value.allFinite()) {
        return name + "needs a control frame (>= 0) or a control value of finite numbers (got " +
               std::to_string(k.control_value.size()) + " numbers)";
      }
    } else if (k.control_value.size() != dims || !k.control_value.allFinite()) {
      return name + "control value needs " + std::to_string(dims) + " finite numbers (got " +
             std::to_string(k.control_value.size()) + ")";
    }
  }
  for (size_t i = 0; i < hard.size(); ++i) {
    const HardKeyframe& k = hard[i];
    const std::string name = "hard keyframe " + std::to_string(i + 1) + ": ";
    if (!in(k.frame, frames_x)) {
      return name + "frame " + std::to_string(k.frame) + " is outside the original's frames 0.." +
             std::to_string(frames_x - 1);
    }
    if (!in_y(k.control_frame)) {
      return name + "control frame " + std::to_string(k.control_frame) + " is outside " +
             control_frames();
    }
    for (size_t j = 0; j < i; ++j) {
      if (hard[j].control_frame == k.control_frame)
        return name + "control frame already keyed by hard keyframe " + std::to_string(j + 1);
    }
  }
  for (size_t i = 0; i < negative.size(); ++i) {
    const NegativeKeyframe& k = negative[i];
    if (k.first > k.last || !in(k.first, frames_x) || !in(k.last, frames_x)) {
      return "negative keyframe " + std::to_string(i + 1) + ": frames " + std::to_string(k.first) +
             ".." + std::to_string(k.last) + " are not a range within the original's frames 0.." +
             std::to_string(frames_x - 1);
    }
  }
  if (!clips.empty()) {
    long long sum = 0;
    for (size_t c = 0; c < clips.size(); ++c) {
      if (clips[c] < 1)
        return "clip " + std::to_string(c + 1) + " has " + std::to_string(clips[c]) + " frames";
      sum += clips[c];
    }
    if (sum != frames_x) {
      return "the clips have " + std::to_string(sum) + " frames in all, the original has " +
             std::to_string(frames_x);
    }
  }
  return {};
}

}  // namespace mamm::align
