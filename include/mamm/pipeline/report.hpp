// The report of a run, one set of keys for `mamm align --report`, mamm.align's report dict and the
// studio's result.json.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "mamm/align/constraints.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/ot/fsugw_result.hpp"
#include "mamm/pipeline/run_alignment.hpp"

namespace mamm::pipeline {

/// {"structure", "spread", "fidelity", "static", "jitter"} (ALGORITHM.md §7).
nlohmann::json quality_json(const align::Quality& q);

/// quality_json(outcome.quality) plus what a viewer sees (§7): {"pops", "flips",
/// "largest_turn_degrees", "height_outside": {"root", "lowest"} (fractions of the skeleton
/// height), "foot_skate": {"output", "original", "ratio"} (skeleton heights per second),
/// "blend_worst_degrees"} and "foot_lock" (whether the feet were locked).
nlohmann::json quality_json(const Outcome& outcome, bool foot_locked);

/// {"gw", "w", "kl", "entropy", "objective"}.
nlohmann::json terms_json(const ot::FsugwTerms& t);

/// The whole report: {"mamm_version", "status", "message", "inputs": {"motion", "motion_frames",
/// "motion_fps", "leading_frames_dropped", "frames_used", "up" (the axis used: "y", "-z", ...),
/// "feet": {"found", "how", "legs"}, "control", "control_type", "control_frames", "control_dims",
/// "labels"}, "options": options_json(options), "keyframes":
/// {"soft", "hard", "negative"} counts, "stages": [{"frames_x", "frames_y", "patches_x",
/// "patches_y", "seconds", "solves", "gw_evaluations", "losses"}], "seconds", "gw_evaluations",
/// "warm_started", "schedule" (the one that ran: "library" when the fast one switched),
/// "library_schedule" (only when it ran: LibraryScheduleReport's fields), "quality" (quality_json
/// of the outcome), "output": {"frames", "fps"}, "provenance" (when the alignment succeeded):
/// {"clip", "frame", "weight"} (one entry per output frame: Provenance::clip, ::frame, ::weight),
/// "share" (one per clip, summing to 1)}. "inputs" also lists "clips": [{"motion", "first_frame"
/// (in the frames used), "frames_used", "motion_frames", "motion_fps", "leading_frames_dropped"}],
/// one entry for a single original; the other "inputs" fields describe the first clip, except
/// "frames_used" (all clips).
nlohmann::json report_json(const PreparedOriginal& original, const PreparedControl& control,
                           const RunOptions& options, const align::Constraints& constraints,
                           const Outcome& outcome);

}  // namespace mamm::pipeline
