// One alignment run as every front end does it: check the keyframes against both sides, align
// (or re-align from a previous plan), decode the output on the original's skeleton and measure its
// quality. Pure apart from the progress callback: prepared inputs in, an outcome out.
#pragma once

#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/constraints.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::pipeline {

/// Which clip of the original each output frame comes from. Output frame f blends, through every
/// output patch i covering it (at offset t), the original frames j + t of the patches j of plan
/// row i with the row's weights normalised to 1; averaged over those patches this gives f a
/// distribution over the original's frames (as vote_contacts weighs contacts).
struct Provenance {
  /// #frames_y: the clip (index into PreparedOriginal::clips) with the most of f's weight.
  std::vector<int> clip;
  /// #frames_y: within that clip, the frame (working rate, 0 = the clip's first frame in X) with
  /// the most weight.
  std::vector<int> frame;
  /// #frames_y: the share of f's weight that `clip` holds (0..1).
  std::vector<double> weight;
  /// #clips: each clip's share of the output, the mean over output frames of its weight; sums to
  /// 1.
  std::vector<double> share;
};

/// Provenance of an output of `frames_y` frames through `plan` (#patches_y by #patches_x) over an
/// original whose clips start at `clip_first` (ascending, first 0) in its `frames_x` frames. A
/// frame of a hard keyframe's patch (a one-hot plan row, whose frames the blend copies from the
/// original) draws all its weight from the original frame it copies.
Provenance provenance(const Eigen::MatrixXd& plan, const std::vector<int>& clip_first, int frames_x,
                      int frames_y, int patch, bool loop);

/// What the library schedule did in a run (docs/libraries.md, "The library schedule").
struct LibraryScheduleReport {
  bool used = false;       ///< the run aligned to a selection of the library
  bool automatic = false;  ///< the fast schedule switched to it by itself (kLibraryAutoFrames)
  int library_frames = 0;  ///< the whole library's frames
  int frames = 0;          ///< frames selected (what the dense step aligned to)
  int segments = 0;        ///< their segments (each a clip of the sub-library)
  int candidates = 0;      ///< library patches clustered (0: everything usable was kept)
  int clusters = 0;        ///< representatives
  double seconds = 0.0;    ///< the selection's time (the dense step's is result.seconds)
  /// Each frame of the sub-library (result.plan's columns are its patches): its frame in the
  /// library's X. Empty unless used.
  std::vector<int> frame_of;
  /// One line for stderr and the report: "library schedule (automatic above 12000 frames):
  /// 4012 of 100000 frames in 131 segments, from 512 representatives of 25000 patches, 3.2 s".
  std::string note;
};

/// What a run produced.
struct Outcome {
  align::AlignResult result;  ///< status, output features (#frames_y by C), plan, stages
  /// result.output decoded on the original's skeleton at the working rate, no faster than
  /// RunOptions::speed_limit lets it move, its planted feet locked (RunOptions::foot_lock);
  /// empty unless ok.
  motion::Motion output;
  align::Quality quality;  ///< ALGORITHM.md §7 figures of the output features (unless ok: zeros)
  motion::PhysicalQuality physical;  ///< pops, flips, height and foot skate of `output` (§7)
  motion::DecodeReport blend;        ///< how far apart the blended rotations were (the flip check)
  /// Output frames whose pose fell behind the blend under RunOptions::speed_limit.
  int limited_frames = 0;
  /// #frames_y by original.feet.contact_joints().size(): each output frame's contacts, the plan's
  /// weighted vote of the original frames it blends (empty without feet).
  Eigen::MatrixXd contacts;
  /// Per output frame the clip and frame it draws most from, per clip its share (empty unless ok).
  Provenance provenance;
  /// The library schedule's selection (`used` false under the dense schedules). When used,
  /// result.plan's columns are the patches of the selected sub-library (pipeline::sub_original),
  /// not of the whole library, and `quality` is measured against the sub-library; provenance is
  /// mapped back to the real clips and frames.
  LibraryScheduleReport library;

  bool ok() const { return result.ok(); }
};

/// Empty when `constraints` fit the two sides (align::Constraints::validate) and their negative
/// ranges leave at least patch + 2 consecutive original frames usable; else the message.
std::string check_constraints(const align::Constraints& constraints,
                              const PreparedOriginal& original, const PreparedControl& control,
                              int patch);

/// Output contacts from the original's (#frames_x by K) through a plan (#patches_y by #patches_x,
/// rows = output patches) of sequences of frames_y and frames_x frames: each output frame gets
/// the mean, over the output patches covering it, of the plan-weighted contacts of the original
/// frames at the same place in the patches they blend. #frames_y by K, values in [0, 1].
Eigen::MatrixXd vote_contacts(const Eigen::MatrixXd& plan, const Eigen::MatrixXd& original_contacts,
                              int frames_y, int patch, bool loop);

/// Aligns `original` to `control` under options.align with `constraints` (already mapped to the
/// working frames, see control::keyframes_from_json; a library original's clips are added to
/// them, align::Constraints::clips); with `warm`, align::realign from it. An
/// alignment that does not succeed is returned as its status and message (nothing decoded); the
/// front ends report it as the alignment's failure, not the control file's. `quality_ref`, when
/// given, must be quality_reference(original.X, options.align.patch) (the studio keeps it).
/// Under the library schedule (effective_schedule: asked for, or the fast schedule above
/// kLibraryAutoFrames) it selects part of the library and aligns to that (library_schedule.hpp,
/// Outcome::library); `warm` and `quality_ref` are then not used (warm_message says so).
Outcome run_alignment(const PreparedOriginal& original, const PreparedControl& control,
                      const RunOptions& options, const align::Constraints& constraints = {},
                      const align::ProgressCallback& progress = {},
                      const align::WarmStart* warm = nullptr,
                      const align::QualityReference* quality_ref = nullptr);

}  // namespace mamm::pipeline
