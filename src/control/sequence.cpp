#include "mamm/control/sequence.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mamm::control {
namespace {

// Row j of the result samples the input at position pos(j) in input frames.
template <class Pos>
Eigen::MatrixXd sample(const Eigen::MatrixXd& v, int frames, bool nearest, Pos pos) {
  const int n = static_cast<int>(v.rows());
  Eigen::MatrixXd out(frames, v.cols());
  for (int j = 0; j < frames; ++j) {
    const double p = std::clamp(pos(j), 0.0, static_cast<double>(n - 1));
    if (nearest) {
      out.row(j) = v.row(std::clamp(static_cast<int>(std::lround(p)), 0, n - 1));
    } else {
      const int f0 = std::min(static_cast<int>(std::floor(p)), n - 1);
      const int f1 = std::min(f0 + 1, n - 1);
      const double w = p - f0;
      out.row(j) = v.row(f0) + w * (v.row(f1) - v.row(f0));
    }
  }
  return out;
}

}  // namespace

Sequence resample(const Sequence& seq, double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw std::invalid_argument("control::resample: fps must be positive");
  Sequence out = seq;
  out.fps = fps;
  if (seq.frames() == 0 || fps == seq.fps) return out;
  const int n = static_cast<int>(std::floor(seq.duration() * fps + 1e-6)) + 1;
  out.values =
      sample(seq.values, n, seq.kind == "labels", [&](int j) { return j / fps * seq.fps; });
  return out;
}

Sequence stretch(const Sequence& seq, int frames) {
  if (frames < 1) throw std::invalid_argument("control::stretch: frames must be >= 1");
  Sequence out = seq;
  if (seq.frames() == 0 || frames == seq.frames()) return out;
  const double scale = frames > 1 ? (seq.frames() - 1) / static_cast<double>(frames - 1) : 0.0;
  out.values = sample(seq.values, frames, seq.kind == "labels", [&](int j) { return j * scale; });
  return out;
}

}  // namespace mamm::control
