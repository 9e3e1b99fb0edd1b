#include "mamm/pipeline/preview.hpp"

#include <algorithm>
#include <cmath>

#include "mamm/motion/features.hpp"

namespace mamm::pipeline {

align::AlignOptions preview_options(const align::AlignOptions& full) {
  align::AlignOptions p = full;
  p.stages = std::min(full.stages, 2);
  p.rounds = std::min(full.rounds, 4);
  p.solver_iterations = std::min(full.solver_iterations, 15);
  return p;
}

int map_frame(int f, int n, int m) {
  const double pos = (f + 0.5) * m / static_cast<double>(n) - 0.5;
  return std::clamp(static_cast<int>(std::lround(pos)), 0, m - 1);
}

Preview run_preview(const PreparedOriginal& original, const PreparedControl& control,
                    const align::AlignOptions& options, const align::Constraints& constraints,
                    const align::ProgressCallback& progress) {
  const Eigen::MatrixXd& X = original.X;
  const Eigen::MatrixXd& Y = control.y.values;
  const int fx = static_cast<int>(X.rows()), fy = static_cast<int>(Y.rows());
  constexpr int kDown = 3;
  Preview p;
  const int gx = std::max(fx / kDown, 2 * options.patch);
  const int gy = std::max(fy / kDown, options.patch + 1);
  p.scaled = gx < fx && gy < fy;
  p.frames_x = p.scaled ? gx : fx;
  p.frames_y = p.scaled ? gy : fy;
  const Eigen::MatrixXd Xa = p.scaled ? align::resample_frames(X, gx, false) : X;
  const Eigen::MatrixXd Ya = p.scaled ? align::resample_frames(Y, gy, options.loop) : Y;
  align::Constraints cons = constraints;
  if (p.scaled) {
    for (align::SoftKeyframe& s : cons.soft) {
      s.frame = map_frame(s.frame, fx, gx);
      if (s.control_frame >= 0) s.control_frame = map_frame(s.control_frame, fy, gy);
    }
    std::vector<align::HardKeyframe> hard;
    for (align::HardKeyframe h : cons.hard) {
      h.frame = map_frame(h.frame, fx, gx);
      h.control_frame = map_frame(h.control_frame, fy, gy);
      if (std::none_of(hard.begin(), hard.end(), [&](const align::HardKeyframe& o) {
            return o.control_frame == h.control_frame;
          })) {
        hard.push_back(h);
      }
    }
    cons.hard = hard;
    for (align::NegativeKeyframe& n : cons.negative) {
      n.first = map_frame(n.first, fx, gx);
      n.last = map_frame(n.last, fx, gx);
    }
  }
  p.outcome.result = align::align(Xa, Ya, options, cons, progress);
  if (!p.outcome.result.ok()) return p;
  Eigen::MatrixXd features = p.scaled
                                 ? align::resample_frames(p.outcome.result.output, fy, options.loop)
                                 : p.outcome.result.output;
  // Pin hard keyframes exactly, as the full schedule does.
  for (const align::HardKeyframe& h : constraints.hard)
    features.row(h.control_frame) = X.row(h.frame);
  p.outcome.output = motion::decode(features, original.layout, original.motion);
  return p;
}

}  // namespace mamm::pipeline
