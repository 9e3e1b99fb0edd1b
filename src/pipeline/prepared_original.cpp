#include "mamm/pipeline/prepared_original.hpp"

#include <algorithm>
#include <cmath>

#include "mamm/io/error.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"
#include "mamm/pipeline/format_number.hpp"

namespace mamm::pipeline {
namespace {

// Numbers in messages.
const auto num = format_number;

// Frames [first, first + count) of a motion.
motion::Motion cut(const motion::Motion& m, int first, int count) {
  motion::Motion out = motion::drop_leading(m, first);
  out.translations.conservativeResize(count, Eigen::NoChange);
  out.rotations.resize(static_cast<size_t>(count) * static_cast<size_t>(m.joints()));
  return out;
}

}  // namespace

int min_frames(int patch) { return patch + 1; }

control::KeyframeTiming PreparedOriginal::keyframe_timing(double fps) const {
  control::KeyframeTiming t;
  t.fps = fps;
  t.original_fps = source_fps;
  t.trimmed = trimmed;
  return t;
}

PreparedOriginal prepare_original(const motion::Motion& source, const RunOptions& options,
                                  const std::string& name) {
  if (const std::string m = options.validate(); !m.empty()) throw std::invalid_argument(m);
  if (const std::string v = source.skeleton.validate(); !v.empty()) throw io::IoError(name, 0, v);
  const int patch = options.align.patch;
  const int need = min_frames(patch);
  const std::string need_text =
      "need at least " + std::to_string(need) + " (two patches of " + std::to_string(patch) + ")";
  PreparedOriginal o;
  o.name = name;
  o.source_frames = source.frames();
  o.source_fps = source.fps;
  if (source.frames() < 1) throw io::IoError(name, 0, "has no frames; " + need_text);
  motion::Motion m = motion::resample(source, options.fps);
  const int trimmed = options.trim < 0 ? motion::leading_outliers(m) : options.trim;
  if (m.frames() - trimmed < need) {
    throw io::IoError(name, 0,
                      "too short: " + std::to_string(m.frames()) + " frames at " +
                          num(options.fps) + " fps after trimming " + std::to_string(trimmed) +
                          ", " + need_text);
  }
  m = motion::drop_leading(m, trimmed);
  o.trimmed = o.trimmed_outliers = trimmed;
  if (options.range) {
    // Seconds of the original on its own clock (before trimming).
    const int f0 =
        std::max(0, static_cast<int>(std::lround(options.range->start * options.fps)) - trimmed);
    const int f1 = std::min(
        static_cast<int>(std::lround(options.range->end * options.fps)) - trimmed, m.frames() - 1);
    if (f1 - f0 + 1 < need) {
      throw io::IoError(name, 0,
                        "the range " + to_string(*options.range) + " s leaves " +
                            std::to_string(std::max(f1 - f0 + 1, 0)) + " frames at " +
                            num(options.fps) + " fps after trimming " + std::to_string(trimmed) +
                            ", " + need_text);
    }
    m = cut(m, f0, f1 - f0 + 1);
    o.trimmed += f0;
  }
  o.motion = std::move(m);
  o.layout = motion::feature_layout(o.motion, options.up);
  o.X = motion::encode(o.motion, o.layout);
  if (!o.X.allFinite())
    throw io::IoError(name, 0, "the motion's values give NaN or infinite features");
  o.feet = motion::find_feet(o.motion.skeleton, o.layout.up);
  if (o.feet.found()) {
    const Eigen::MatrixXd fk = motion::forward_kinematics(o.motion);
    o.floor = motion::floor_height(fk, o.feet, o.layout.up);
    o.contacts = motion::detect_contacts(o.motion, fk, o.feet, o.layout.up, o.floor);
    o.swing = motion::swing_clearance(o.motion, fk, o.feet, o.layout.up, o.floor);
  }
  return o;
}

}  // namespace mamm::pipeline
