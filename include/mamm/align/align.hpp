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
  int stage = 0;  ///< 0-based
  int stages = 0;
  int round = 0;  ///< 0-based round within the stage (-1: the stage's GW-only start)
  int rounds = 0;
  double fraction = 0.0;  ///< 0..1 of the whole alignment's solves
};

/// Called after every solve; return false to cancel (align then returns AlignStatus::Cancelled).
using ProgressCallback = std::function<bool(const Progress&)>;

struct StageReport {
  int frames_x = 0, frames_y = 0;    ///< sequence lengths at this stage
  int patches_x = 0, patches_y = 0;  ///< plan columns / rows (without soft-keyframe examples)
  double seconds = 0.0;
  int solves = 0;                ///< solves, reuse rounds included
  long long gw_evaluations = 0;  ///< GW gradients evaluated in this stage
  ot::FsugwTerms terms;          ///< loss terms of the stage's last solve
};

struct AlignResult {
  AlignStatus status = AlignStatus::InvalidInput;
  std::string message;
  /// #frames_y by C output features X' (same channels as the original X).
  Eigen::MatrixXd output;
  /// #patches_y by #patches_x final plan (rows = output patches, columns = original patches).
  Eigen::MatrixXd plan;
  /// #frames_y by #frames_x frame weights of the output: output = output_weights · X exactly
  /// (patch::blend_weights of the plan, hard keyframes' frames as one-hot rows; each row sums to
  /// 1). Filled by the fast schedule when the original has fewer frames than channels (then it
  /// is smaller than the output; align::quality takes its distances through it); else empty.
  Eigen::MatrixXd output_weights;
  std::vector<StageReport> stages;
  double seconds = 0.0;
  long long gw_evaluations = 0;  ///< GW gradients evaluated in total
  /// realign(): true when it started from the previous plan, false when it fell back to a full
  /// align() (warm_message says why). Always false for align().
  bool warm_started = false;
  std::string warm_message;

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
AlignResult align(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                  const AlignOptions& options = {}, const Constraints& constraints = {},
                  const ProgressCallback& progress = {});

/// How realign() continues from a previous alignment.
struct WarmStart {
  /// The previous result's `plan`: #patches_y' by #patches_x, from an align() or realign() of the
  /// same original X with the same patch size and loop setting.
  Eigen::MatrixXd plan;
  /// The previous control (#frames_y' by #dims, the same units as the new one), optional. Given,
  /// each new control patch starts from the plan row of the previous control patch nearest to it
  /// (Euclidean, the same index on a tie): unchanged parts keep their rows, an edited or appended
  /// part starts from the rows of the parts it resembles. Empty (or of another width), the rows
  /// are kept when #patches_y' equals the new count and resampled linearly in time otherwise
  /// (circularly with options.loop).
  Eigen::MatrixXd control;
  /// Extract-solve-blend rounds run at the final stage, 1 to 1000. Default: 3 (with the fast
  /// schedule one full solve started from the plan, then two rounds reusing it; the exact
  /// schedule solves in full every round, only the first from the plan).
  int rounds = 3;
  /// Mirror-descent iterations per solve in those rounds, 1 to 10000 (options.solver_iterations is
  /// the cold schedule's). Default: 12: from a plan that already fits, more iterations change the
  /// quality figures by under 0.01 (tests/align/test_warm_start.cpp).
  int iterations = 12;
};

/// Re-alignment after an edit of the control (or of the constraints or weights): instead of the
/// whole coarse-to-fine pyramid, starts at the final stage from `warm.plan` (its rows mapped to the
/// new control's patches as WarmStart says) — the output is first blended from it, and the first
/// solve's mirror descent starts from it — and runs `warm.rounds` rounds there. The result is the
/// same kind as align()'s; for a small edit it stays close to what a full align() of the edited
/// control gives (tests/align/test_warm_start.cpp measures how close) at a fraction of the cost.
/// When the plan cannot be used (its column count is not X's final patch count, it is empty,
/// negative or not finite) it runs align() instead and says why in `warm_message` (`warm_started`
/// false). Pure, like align().
AlignResult realign(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const WarmStart& warm,
                    const AlignOptions& options = {}, const Constraints& constraints = {},
                    const ProgressCallback& progress = {});

}  // namespace mamm::align
