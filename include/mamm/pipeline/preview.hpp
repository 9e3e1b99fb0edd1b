// A quick first look at an alignment (the studio shows it while the full schedule runs): the same
// weights on sequences 3x shorter (what the coarse stages see), 2 stages of 4 rounds, then the
// output upsampled to the control's length, hard keyframes pinned exactly.
#pragma once

#include "mamm/align/align_options.hpp"
#include "mamm/align/constraints.hpp"
#include "mamm/pipeline/run_alignment.hpp"

namespace mamm::pipeline {

/// The preview's schedule for the full options: at most 2 stages, 4 rounds, 15 iterations.
align::AlignOptions preview_options(const align::AlignOptions& full);

/// Frame f of a sequence of n frames mapped to its nearest frame after resampling to m frames
/// (align::resample_frames's sample positions), clamped to 0..m-1.
int map_frame(int f, int n, int m);

/// A preview and the lengths it aligned at.
struct Preview {
  /// result: the alignment of the shortened sequences (plan #patches of frames_y by of frames_x);
  /// output: decoded at the control's full length; quality is not computed (zeros).
  Outcome outcome;
  int frames_x = 0, frames_y = 0;  ///< the lengths aligned (the originals' when not shortened)
  bool scaled = false;             ///< both sides were shortened
};

/// Runs the preview of `original` to `control` with `preview` (preview_options of the full ones)
/// and the full-length `constraints` (mapped to the short lengths, duplicates dropped).
Preview run_preview(const PreparedOriginal& original, const PreparedControl& control,
                    const align::AlignOptions& preview, const align::Constraints& constraints,
                    const align::ProgressCallback& progress = {});

}  // namespace mamm::pipeline
