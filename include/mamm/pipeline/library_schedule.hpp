// The library schedule at the pipeline level (docs/libraries.md, "The library schedule"): select
// the part of a large library worth aligning to (align::select_library), align to that sub-library
// with the dense fast schedule, and map what the report says about clips and frames back to the
// real library. pipeline::run_alignment dispatches to it; every front end gets it from there.
#pragma once

#include <string>
#include <vector>

#include "mamm/align/constraints.hpp"
#include "mamm/align/library_select.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// Above this many original frames (working rate) the fast schedule switches to the library
/// schedule by itself (docs/libraries.md has the measurements: the dense schedule's D_X alone is
/// 8 (L_X)^2 bytes, 1.1 GB here, and its time grows with the square). The exact schedule never
/// switches.
constexpr int kLibraryAutoFrames = 12000;

/// The schedule a run under `options` uses for an original of `frames` frames:
/// options.align.schedule, except Schedule::Fast above kLibraryAutoFrames, which is
/// Schedule::Library.
align::Schedule effective_schedule(const RunOptions& options, int frames);

/// The selection options the library schedule uses under `options` (budget
/// options.align.library_budget, threads options.align.thread_count()).
align::SelectOptions select_options(const RunOptions& options);

/// `original` restricted to `segments` (ascending frame ranges of its X, each inside one clip,
/// align::Selection::segments): X, motion, contacts in the segments' order, each segment its own
/// clip (named "CLIP frames A-B", A and B the clip's own working-rate frames, B exclusive), so
/// that no patch crosses a segment. Feet, floor, swing clearance and the layout are the
/// original's.
PreparedOriginal sub_original(const PreparedOriginal& original,
                              const std::vector<align::Segment>& segments);

/// Keyframes on `original`'s frames moved onto the sub-library of `selection` (every hard and
/// soft keyframe's frame lies in a segment: select_library keeps them); negative ranges are
/// dropped (the selection holds none of their frames). Throws std::invalid_argument naming a
/// keyframe whose frame was not selected.
align::Constraints constraints_on(const align::Constraints& constraints,
                                  const align::Selection& selection);

}  // namespace mamm::pipeline
