// The MAMM pipeline: coarse-to-fine FSUGW alignment of an original motion to a control sequence.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "mamm/align/align_options.hpp"
#include "mamm/align/constraints.hpp"
#include "mamm/ot/fsugw_result.hpp"

namespace mamm::align {

enum class AlignStatus { Success, InvalidInput, Cancelled, NumericalIssue };
const char* to_string(AlignStatus s);

/// Where a running alignment is; passed to the progress callback after every solve.
struct Progress {
  int stage = 0;            ///< 0-based
  int stages = 0;
  int round = 0;            ///< 0-based round within the stage (-1: the stage's GW-only start)
  int rounds = 0;
  double fraction = 0.0;    ///< 0..1 of the whole alignment's solves
};

/// Called after every solve; return false to cancel (align then returns AlignStatus::Cancelled).
using ProgressCallback = std::function<bool(const Progress&)>;

struct StageReport {
  int frames_x = 0, frames_y = 0;    ///< sequence lengths at this stage
  int patches_x = 0, patches_y = 0;  ///< plan columns / rows (without soft-keyframe examples)
  double seconds = 0.0;
  int solves = 0;                    ///< solver calls (each solver_iterations GW gradients)
  ot::FsugwTerms terms;              ///< loss terms of the stage's last solve
};

struct AlignResult {
  AlignStatus status = AlignStatus::InvalidInput;
  std::string message;
  /// #frames_y by C output features X' (same channels as the original X).
  Eigen::MatrixXd output;
  /// #patches_y by #patches_x final plan (rows = output patches, columns = original patches).
  Eigen::MatrixXd plan;
  std::vector<StageReport> stages;
  double seconds = 0.0;
  long long gw_evaluations = 0;  ///< GW gradients evaluated in total

  bool ok() const { return status == AlignStatus::Success; }
};

/// Stage lengths (GenMM's rule, ALGORITHM.md §4): start at round(0.25 L), grow by 1/0.75 (+1 if
/// rounding repeats a length) while below L, end at L; at most `stages` of them, the finest kept,
/// never shorter than `min_length`. 594 -> [148, 197, 263, 351, 468, 594].
std::vector<int> pyramid(int length, int stages, int min_length);

/// Linear resampling of frames to `length` rows (align_corners = false); circular wraps the ends.
Eigen::MatrixXd resample_frames(const Eigen::MatrixXd& X, int length, bool circular);

/// Aligns the original X (#frames_x by C features) to the control Y (#frames_y by #dims, same
/// frame rate): the output has #frames_y frames whose patch-distance structure follows Y's while
/// every patch is a blend of X's patches. Pure: matrices in, result out; no I/O, no printing.
AlignResult align(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const AlignOptions& options = {},
                  const Constraints& constraints = {}, const ProgressCallback& progress = {});

}  // namespace mamm::align
