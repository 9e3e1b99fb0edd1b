#include "mamm/pipeline/suggest_keyframes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "mamm/patch/patches.hpp"

namespace mamm::pipeline {

std::vector<Suggestion> suggest_keyframes(const Eigen::MatrixXd& plan, int frames_y, int frames_x,
                                          const align::AlignOptions& opt, int count) {
  std::vector<Suggestion> all;
  const patch::PatchSpec sy{opt.patch, opt.loop};
  const patch::PatchSpec sx{opt.patch, false};
  if (plan.rows() == 0 || plan.cols() == 0) return {};
  for (Eigen::Index r = 0; r < plan.rows(); ++r) {
    const double total = plan.row(r).sum();
    if (!(total > 0)) continue;
    double h = 0.0;
    Eigen::Index best = 0;
    for (Eigen::Index c = 0; c < plan.cols(); ++c) {
      const double p = plan(r, c) / total;
      if (p > 0) h -= p * std::log(p);
      if (plan(r, c) > plan(r, best)) best = c;
    }
    Suggestion s;
    s.output_frame =
        std::clamp(sy.frame(static_cast<int>(r), opt.patch / 2, frames_y), 0, frames_y - 1);
    s.original_frame =
        std::clamp(sx.frame(static_cast<int>(best), opt.patch / 2, frames_x), 0, frames_x - 1);
    s.entropy = h;
    all.push_back(s);
  }
  std::sort(all.begin(), all.end(), [](const Suggestion& a, const Suggestion& b) {
    return a.entropy != b.entropy ? a.entropy > b.entropy : a.output_frame < b.output_frame;
  });
  std::vector<Suggestion> out;
  for (const Suggestion& s : all) {
    if (static_cast<int>(out.size()) >= count) break;
    const bool near = std::any_of(out.begin(), out.end(), [&](const Suggestion& o) {
      return std::abs(o.output_frame - s.output_frame) < opt.patch;
    });
    if (!near) out.push_back(s);
  }
  return out;
}

}  // namespace mamm::pipeline
