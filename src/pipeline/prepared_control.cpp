#include "mamm/pipeline/prepared_control.hpp"

#include <algorithm>
#include <cmath>

#include "mamm/control/load.hpp"
#include "mamm/io/error.hpp"
#include "mamm/pipeline/format_number.hpp"

namespace mamm::pipeline {
namespace {

// Numbers in messages.
const auto num = format_number;

// At the working rate and stretched; `frames_given` the frames before stretching.
control::Sequence to_working_rate(control::Sequence y, const RunOptions& options,
                                  int& frames_given) {
  if (y.source_fps == 0.0) y.source_fps = y.fps;
  if (y.fps != options.fps) y = control::resample(y, options.fps);
  frames_given = y.frames();
  if (options.seconds)
    y = control::stretch(
        y, std::max(1, static_cast<int>(std::lround(*options.seconds * options.fps))));
  return y;
}

// At the working rate, stretched, checked.
PreparedControl finish(control::Sequence sequence, const RunOptions& options,
                       const std::string& name) {
  PreparedControl c;
  c.name = name;
  control::Sequence y = to_working_rate(std::move(sequence), options, c.frames_given);
  const int patch = options.align.patch;
  if (y.frames() < min_frames(patch)) {
    throw io::IoError(name, 0,
                      "too short: " + std::to_string(y.frames()) + " frames at " +
                          num(options.fps) + " fps (" + num(y.duration()) + " s), need at least " +
                          std::to_string(min_frames(patch)) + " (two patches of " +
                          std::to_string(patch) + ")");
  }
  if (!y.values.allFinite())
    throw io::IoError(name, 0, "the control's values give NaN or infinity");
  c.y = std::move(y);
  return c;
}

// The file as loaded under `options`, at its own rate.
control::Sequence load_file(const std::string& path, const RunOptions& options) {
  if (const std::string m = options.validate(); !m.empty()) throw std::invalid_argument(m);
  const control::Kind kind =
      options.control_type ? *options.control_type : control::infer_kind(path);
  if (options.control_fps && kind == control::Kind::Motion) {
    throw io::IoError(path, 0,
                      "control_fps does not apply to a motion control (a BVH states its own rate)");
  }
  control::Sequence y = control::load(path, kind, options.load_options());
  if (options.control_fps && kind != control::Kind::Sketch && y.fps != *options.control_fps) {
    throw io::IoError(path, 0,
                      "control_fps " + num(*options.control_fps) + " conflicts with the rate " +
                          num(y.fps) + " that the file states");
  }
  y.source_fps = y.fps;
  return y;
}

}  // namespace

control::KeyframeTiming PreparedControl::keyframe_timing(const PreparedOriginal& original,
                                                         double fps) const {
  control::KeyframeTiming t = original.keyframe_timing(fps);
  t.control_frames_given = frames_given;
  t.output_frames = y.frames();
  t.control_offset = y.offset;
  t.control_scale = y.scale;
  return t;
}

control::Sequence load_control(const std::string& path, const RunOptions& options) {
  int given = 0;
  return to_working_rate(load_file(path, options), options, given);
}

PreparedControl prepare_control(const std::string& path, const RunOptions& options) {
  return finish(load_file(path, options), options, path);
}

PreparedControl prepare_control(const control::Sequence& sequence, const RunOptions& options,
                                const std::string& name) {
  if (const std::string m = options.validate(); !m.empty()) throw std::invalid_argument(m);
  if (!(sequence.fps > 0.0) || !std::isfinite(sequence.fps))
    throw io::IoError(name, 0, "the control's rate must be > 0 (got " + num(sequence.fps) + ")");
  if (sequence.frames() < 1 || sequence.dims() < 1)
    throw io::IoError(name, 0, "the control has no values");
  return finish(sequence, options, name);
}

}  // namespace mamm::pipeline
