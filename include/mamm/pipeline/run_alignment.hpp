// One alignment run as every front end does it: check the keyframes against both sides, align
// (or re-align from a previous plan), decode the output on the original's skeleton and measure its
// quality. Pure apart from the progress callback: prepared inputs in, an outcome out.
#pragma once

#include "mamm/align/align.hpp"
#include "mamm/align/constraints.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// What a run produced.
struct Outcome {
  align::AlignResult result;  ///< status, output features (#frames_y by C), plan, stages
  motion::Motion output;      ///< result.output decoded on the original's skeleton at the working rate (empty unless ok)
  align::Quality quality;     ///< ALGORITHM.md §7 figures of the output (unless ok: zeros)

  bool ok() const { return result.ok(); }
};

/// Empty when `constraints` fit the two sides (align::Constraints::validate) and their negative
/// ranges leave at least patch + 2 consecutive original frames usable; else the message.
std::string check_constraints(const align::Constraints& constraints, const PreparedOriginal& original,
                              const PreparedControl& control, int patch);

/// Aligns `original` to `control` under options.align with `constraints` (already mapped to the
/// working frames, see control::keyframes_from_json); with `warm`, align::realign from it. An
/// alignment that does not succeed is returned as its status and message (nothing decoded); the
/// front ends report it as the alignment's failure, not the control file's. `quality_ref`, when
/// given, must be quality_reference(original.X, options.align.patch) (the studio keeps it).
Outcome run_alignment(const PreparedOriginal& original, const PreparedControl& control, const RunOptions& options,
                      const align::Constraints& constraints = {}, const align::ProgressCallback& progress = {},
                      const align::WarmStart* warm = nullptr, const align::QualityReference* quality_ref = nullptr);

}  // namespace mamm::pipeline
