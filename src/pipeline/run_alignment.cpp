#include "mamm/pipeline/run_alignment.hpp"

#include <algorithm>
#include <vector>

#include "mamm/motion/features.hpp"

namespace mamm::pipeline {

std::string check_constraints(const align::Constraints& c, const PreparedOriginal& original, const PreparedControl& control,
                              int patch) {
  const int fx = original.frames();
  if (std::string m = c.validate(fx, control.frames(), control.y.dims()); !m.empty()) return m;
  if (c.negative.empty()) return {};
  // Negative ranges must leave a few whole patches of the original usable.
  std::vector<char> banned(static_cast<size_t>(fx), 0);
  for (const align::NegativeKeyframe& n : c.negative) {
    std::fill(banned.begin() + std::clamp(n.first, 0, fx), banned.begin() + std::clamp(n.last + 1, 0, fx), 1);
  }
  int run = 0, best = 0;
  for (const char b : banned) best = std::max(best, run = b ? 0 : run + 1);
  if (best < patch + 2) {
    return "the negative ranges leave no " + std::to_string(patch + 2) + " consecutive original frames to use (the longest run is " +
           std::to_string(best) + ")";
  }
  return {};
}

Outcome run_alignment(const PreparedOriginal& original, const PreparedControl& control, const RunOptions& options,
                      const align::Constraints& constraints, const align::ProgressCallback& progress, const align::WarmStart* warm,
                      const align::QualityReference* quality_ref) {
  Outcome o;
  if (std::string m = check_constraints(constraints, original, control, options.align.patch); !m.empty()) {
    o.result.status = align::AlignStatus::InvalidInput;
    o.result.message = "keyframes: " + m;
    return o;
  }
  const Eigen::MatrixXd& Y = control.y.values;
  o.result = warm != nullptr ? align::realign(original.X, Y, *warm, options.align, constraints, progress)
                             : align::align(original.X, Y, options.align, constraints, progress);
  if (!o.result.ok()) return o;
  o.output = motion::decode(o.result.output, original.layout, original.motion);
  o.quality = quality_ref != nullptr && quality_ref->patch == options.align.patch
                  ? align::quality(*quality_ref, o.result.output, Y, options.align.loop)
                  : align::quality(original.X, o.result.output, Y, options.align.patch, options.align.loop);
  return o;
}

}  // namespace mamm::pipeline
