// Keyframe constraints of the alignment (ALGORITHM.md §5). Times are frames at the working rate.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mamm::align {

/// A soft keyframe: "around this control sample the output should look like this original pose".
/// The control side is either a control frame (its patch is used) or a control value (a #dims
/// vector, used as a static patch: e.g. a point on the sketch canvas away from the curve). Far
/// from the control, a soft keyframe pushes its pose away (the paper's "negative keyframes").
struct SoftKeyframe {
  int control_frame = -1;         ///< control frame, or -1 when control_value is given
  Eigen::VectorXd control_value;  ///< #dims control sample (used when control_frame < 0)
  int frame = 0;                  ///< original frame whose patch is the example pose
  double weight = 1.0;            ///< > 0; the example's mass is weight / #soft keyframes
};

/// A hard keyframe: the output patch centred at control frame `control_frame` is exactly the
/// original patch centred at `frame`, in every solve and after every blend.
struct HardKeyframe {
  int control_frame = 0;
  int frame = 0;
};

/// A hard negative keyframe: original frames first..last (inclusive) must not appear; every
/// original patch overlapping them is masked out of the plan.
struct NegativeKeyframe {
  int first = 0;
  int last = 0;
};

struct Constraints {
  std::vector<SoftKeyframe> soft;
  std::vector<HardKeyframe> hard;
  std::vector<NegativeKeyframe> negative;
  /// A library original (several clips concatenated in X): each clip's frame count, in X's order,
  /// summing to X's frames. Empty (or one entry): X is one clip. With several, every stage of the
  /// pyramid resamples each clip on its own (in proportion to its length, never below one patch)
  /// and the plan gives no mass to an original patch that spans two clips, so no output patch
  /// blends frames from across a boundary (README, "A library of clips").
  std::vector<int> clips;

  /// True when no keyframe is given (`clips` is not a keyframe).
  bool empty() const { return soft.empty() && hard.empty() && negative.empty(); }
  /// Empty when valid for an original of `frames_x` frames and a control of `frames_y` frames with
  /// `dims` dimensions, else a message naming the keyframe ("hard keyframe 2: frame 900 is outside
  /// the original's frames 0..687"). For a control whose length or width is not known yet (a
  /// stream, align::Stream), frames_y < 0 checks control frames to be >= 0 only, and dims < 0
  /// checks a control value to be one or more finite numbers (its width is checked when the
  /// control arrives).
  std::string validate(int frames_x, int frames_y, int dims) const;
};

}  // namespace mamm::align
