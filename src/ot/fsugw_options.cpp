#include <cmath>
#include <mamm/ot/fsugw_options.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace mamm::ot {

std::string FsugwOptions::validate() const {
  std::vector<std::string> problems;
  auto add = [&problems](const char* rule, auto value) {
    std::ostringstream out;
    out << rule << " (got " << value << ")";
    problems.push_back(out.str());
  };
  if (!(alpha >= 0.0 && alpha <= 1.0)) add("alpha must be in [0, 1]", alpha);
  if (!(lambda >= 0.0)) add("lambda must be >= 0 or +infinity", lambda);
  if (!(epsilon > 0.0 && std::isfinite(epsilon))) add("epsilon must be > 0 and finite", epsilon);
  if (iterations < 1) add("iterations must be >= 1", iterations);
  if (!(tolerance >= 0.0 && std::isfinite(tolerance))) {
    add("tolerance must be >= 0 and finite", tolerance);
  }
  if (step_rule != StepRule::Capped && step_rule != StepRule::InverseEpsilon) {
    add("step_rule must be Capped or InverseEpsilon", static_cast<int>(step_rule));
  }
  if (gradient_marginal != GradientMarginal::Current &&
      gradient_marginal != GradientMarginal::Target) {
    add("gradient_marginal must be Current or Target", static_cast<int>(gradient_marginal));
  }
  if (sinkhorn_iterations < 1) add("sinkhorn_iterations must be >= 1", sinkhorn_iterations);
  if (threads < 1 || threads > 64) add("threads must be from 1 to 64", threads);
  if (!(sinkhorn_tolerance > 0.0 && std::isfinite(sinkhorn_tolerance))) {
    add("sinkhorn_tolerance must be > 0 and finite", sinkhorn_tolerance);
  }
  std::string joined;
  for (const std::string& p : problems) {
    if (!joined.empty()) joined += "; ";
    joined += p;
  }
  return joined;
}

const char* to_string(StepRule rule) {
  switch (rule) {
    case StepRule::Capped:
      return "capped";
    case StepRule::InverseEpsilon:
      return "inverse_epsilon";
  }
  return "unknown";
}

const char* to_string(GradientMarginal marginal) {
  switch (marginal) {
    case GradientMarginal::Current:
      return "current";
    case GradientMarginal::Target:
      return "target";
  }
  return "unknown";
}

}  // namespace mamm::ot
