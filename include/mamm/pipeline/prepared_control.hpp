// The control as every front end aligns it: loaded (control::load with RunOptions::load_options),
// resampled to the working rate, stretched to RunOptions::seconds, checked against the same
// minimum length as the original.
#pragma once

#include <string>

#include "mamm/control/keyframes.hpp"
#include "mamm/control/sequence.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// The control, ready to align.
struct PreparedControl {
  std::string name;      ///< the file (or "control", "<array>") named in messages and reports
  control::Sequence y;   ///< #frames by #dims at the working rate; offset/scale: its canvas map
  int frames_given = 0;  ///< frames at the working rate before RunOptions::seconds stretched it

  int frames() const { return y.frames(); }
  /// `original`'s keyframe timing with this control's side filled in (output frames, the canvas
  /// map of a sketch, the clock of the frames as given).
  control::KeyframeTiming keyframe_timing(const PreparedOriginal& original, double fps) const;
};

/// The control file `path` as the aligner sees it (kind: options.control_type, else inferred),
/// at the working rate and stretched, without the length check of prepare_control: what `mamm
/// control` and mamm.load_control show. Throws io::IoError naming the file.
control::Sequence load_control(const std::string& path, const RunOptions& options);

/// Loads the control file `path` (kind: options.control_type, else inferred from the file).
/// Throws io::IoError naming the file.
PreparedControl prepare_control(const std::string& path, const RunOptions& options);

/// A control already in memory (a studio drawing, a Python array, an encoded motion) at any rate:
/// resampled to the working rate (labels: nearest), stretched, checked. Throws io::IoError naming
/// `name`.
PreparedControl prepare_control(const control::Sequence& sequence, const RunOptions& options,
                                const std::string& name);

}  // namespace mamm::pipeline
