// Streaming alignment (docs/streaming.md): control frames arrive a few at a time, output frames
// leave as soon as they are final. Built on the offline pieces (ALGORITHM.md §3-4): one FSUGW solve
// over a bounded window of the latest control, warm-started from the previous step's plan.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/align_options.hpp"
#include "mamm/align/constraints.hpp"

namespace mamm::align {

/// Settings of a Stream. Frames are at the working rate (the original's and the control's).
struct StreamOptions {
  /// Latency bound L in frames, >= hop: an output frame is final, and returned by pull(), at the
  /// latest when the control frame L frames after it has been pushed. Default: 15 (0.5 s at 30
  /// fps).
  int lookahead = 15;
  /// Solve every `hop` control frames, 1 to lookahead: steps happen when the count of frames
  /// received is a multiple of hop (and at finish(), and the first cold solve at patch + 1),
  /// never depending on how the frames were
  /// chunked into push() calls, so any chunking gives the same output bytes. Default: 5.
  int hop = 5;
  /// Control frames one step solves over (the latest ones, lookahead included), >= 2 lookahead +
  /// 2 patch: the cost of a step does not grow with the stream. Default: 120 (4 s at 30 fps).
  int window = 120;
  /// Extract-solve-blend rounds per step, 1 to 100. Default: 3.
  int rounds = 3;
  /// Mirror-descent iterations per solve of a step, 1 to 10000 (the first step, cold, runs
  /// align() with the AlignOptions' schedule instead). Default: 12.
  int iterations = 12;

  /// The lookahead for `seconds` at `fps` (rounded to the nearest frame, at least 1).
  static int frames_for(double seconds, double fps);
  /// Empty when every member is in range for a patch of `patch` frames, else one message per bad
  /// member joined by "; ".
  std::string validate(int patch) const;
};

/// A streaming alignment of a known original X to a control that arrives over time.
///
/// The original (#frames_x by C features, all known up front) and its patch distances are set up
/// once. Control frames (#dims each) are pushed as they arrive; every `hop` frames a step solves
/// the plan over the window of the last `window` control frames:
///  - the control's patch distances D_Y are kept for the window's patches and grown by the new
///    patches' rows and columns only (never recomputed whole);
///  - plan rows of patches that cover an already emitted frame are pinned: they are the solve's
///    starting values and are restored after every solve, so the blend of the frames ahead joins
///    the emitted ones without a seam;
///  - the other rows start from the previous step's plan (a new patch from the row of the window
///    patch nearest to it in D_Y) and run `rounds` warm rounds of `iterations` iterations, the
///    coverage weight lambda scaled by min(1, window patches / original patches) (a window too
///    short to cover the original is not pulled to spread over all of it).
/// Then every frame more than lookahead - hop frames behind the newest control frame is blended
/// from pinned rows only, is final, and goes to pull(). The first solve is a cold align() of the
/// window instead, run when patch + 1 frames have arrived (whatever the hop) and releasing
/// nothing, so the step that releases the first frames is a warm one.
///
/// Constraints: negative ranges (original frames never used) and hard keyframes (stream control
/// frame -> original frame, pinned in the solve and the blend when their patch is solved) hold.
/// Soft keyframes (ALGORITHM.md §5) are example pairs appended to every step's solve, as align()
/// appends them: one given by a control value acts from the first solve on; one given by a
/// control frame acts from the first step after its control patch (the patch centred on it) has
/// arrived, and keeps acting with that patch once the window has moved past it (so later control
/// like it is pulled towards its pose too, and control far from it away); one whose control
/// frame never arrives never acts. Its mass is weight / #soft keyframes, as offline.
/// options.loop must be false.
/// Pure apart from its state: matrices in, frames out; no I/O.
class Stream {
 public:
  Stream(const Eigen::MatrixXd& X, const AlignOptions& options = {},
         const StreamOptions& stream = {}, const Constraints& constraints = {});

  /// Appends control frames (#rows by #dims; the first push sets #dims) and runs every step their
  /// count reaches. Returns status(): after a failure (bad rows, a solver failure, a push after
  /// finish()) the stream stays failed and message() says why.
  AlignStatus push(const Eigen::MatrixXd& rows);
  /// Ends the stream: solves the rest and makes every remaining frame final. A stream shorter
  /// than patch + 1 frames fails (InvalidInput).
  AlignStatus finish();
  /// The frames that became final since the last pull(): #frames by C output features, in order.
  Eigen::MatrixXd pull();

  /// Values per original frame (#frames_x by K, e.g. the original's foot contact weights) to be
  /// blended into every output frame with the same plan as its features, hard keyframes included:
  /// what pipeline's vote_contacts does offline. Call before the first push(); a matrix with
  /// another row count or a non-finite entry fails the stream (InvalidInput). Empty: none.
  void carry(const Eigen::MatrixXd& values);
  /// The carried values of the frames the last pull() returned (#frames by K, in order); empty
  /// when nothing is carried.
  Eigen::MatrixXd pull_carried();

  AlignStatus status() const { return status_; }
  bool ok() const { return status_ == AlignStatus::Success; }
  const std::string& message() const { return message_; }
  int received() const { return n_; }          ///< control frames pushed
  int emitted() const { return emitted_; }     ///< frames made final (pulled or not)
  int steps() const { return steps_; }         ///< solves run (cold and warm)
  bool finished() const { return finished_; }  ///< finish() has run
  int channels() const { return static_cast<int>(X_.cols()); }

 private:
  AlignStatus fail(AlignStatus s, const std::string& m);
  void append(const Eigen::MatrixXd& rows, Eigen::Index first, Eigen::Index count);
  bool step(bool last, bool solve_only = false);  // solve_only: the early cold solve, no emission
  void grow_distances(int w0, int patches_end);
  void trim(int w0);
  void activate_examples();
  void factor_examples();

  /// A soft keyframe as the steps' solves use it: one more plan row and column (ALGORITHM.md §5).
  struct Example {
    int index = 0;             // its place in Constraints::soft (messages, the cold solve)
    int column = 0;            // its original patch (centred on its frame)
    int start = -1;            // first control frame of its control patch; -1: given as a value
    double mass = 0.0;         // weight / #soft keyframes (its row's and its column's marginal)
    Eigen::RowVectorXd patch;  // its control patch, flattened as patch::extract; empty until known
  };

  Eigen::MatrixXd X_, Z_;  // original features; their principal coordinates (for distances)
  AlignOptions opt_;
  StreamOptions so_;
  Constraints cons_;
  int lx_ = 0;
  double n_x_ = 1.0;
  Eigen::MatrixXd D_X_;                 // lx by lx, normalised
  Eigen::MatrixXd U_X_, W_X_;           // its factors (double solves)
  Eigen::MatrixXf D_Xf_, U_Xf_, W_Xf_;  // D_X and its factors for single-precision solves
  std::vector<int> masked_columns_;
  std::vector<Example> examples_;          // values first, then by start
  int active_ = 0;                         // examples_[0, active_) are in the solves
  int factored_ = 0;                       // the examples D_Xa_ and its factors include
  Eigen::MatrixXd D_Xa_, U_Xa_, W_Xa_;     // (lx + factored_)^2 D_X with the examples (double)
  Eigen::MatrixXf D_Xaf_, U_Xaf_, W_Xaf_;  // the same for single-precision solves

  AlignStatus status_ = AlignStatus::Success;
  std::string message_;
  bool finished_ = false;
  int dims_ = -1;
  int n_ = 0;        // control frames received
  int emitted_ = 0;  // frames final
  int steps_ = 0;
  Eigen::MatrixXd y_;  // control frames [y0_, n_)
  int y0_ = 0;
  Eigen::MatrixXd d_y_;  // raw patch distances of patches [p0_, p1_)
  int p0_ = 0, p1_ = 0;
  Eigen::MatrixXd plan_;  // rows of patches [q0_, q0_ + rows), each summing to 1
  int q0_ = 0;
  Eigen::MatrixXd z_out_;  // emitted frames [z0_, emitted_) in Z's coordinates
  int z0_ = 0;
  Eigen::MatrixXd pending_;          // final, not yet pulled
  Eigen::MatrixXd carried_;          // #frames_x by K values blended like the features (carry())
  Eigen::MatrixXd pending_carried_;  // their blends for the frames in pending_
  Eigen::MatrixXd pulled_carried_;   // those of the last pull()
};

}  // namespace mamm::align
