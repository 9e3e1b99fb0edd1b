// A pen's points resampled at a fixed rate as they arrive: the sketch input of `mamm stream` and
// of the studio's live mode (docs/streaming.md).
#pragma once

#include <Eigen/Core>

namespace mamm::control {

/// Frame k is the pen's position at t0 + k / fps (t0: the first point's time), linear between the
/// points around it, and final once a point at or after that time has arrived. No smoothing and
/// no centring (a stream has no whole curve; only the patch distances, normalised per window,
/// reach the solver). A pen-up gap is crossed in a straight line, as sketch_to_sequence does.
class SketchStream {
 public:
  /// fps > 0: the working rate.
  explicit SketchStream(double fps) : fps_(fps) {}

  /// The frames that point (x, y at time t seconds) makes final: #frames by 2, in order. The
  /// caller checks that t does not go back (last_time()).
  Eigen::MatrixXd add(double x, double y, double t);

  bool started() const { return started_; }   ///< a point has arrived
  double start_time() const { return t0_; }   ///< the first point's time (when started)
  double last_time() const { return t_; }     ///< the latest point's time (when started)
  long long frames() const { return next_; }  ///< frames made final so far

 private:
  double fps_;
  bool started_ = false;
  double t0_ = 0.0, t_ = 0.0, x_ = 0.0, y_ = 0.0;
  long long next_ = 0;  // the next frame to make final
};

}  // namespace mamm::control
