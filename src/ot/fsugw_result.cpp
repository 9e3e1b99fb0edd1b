#include <cstdio>
#include <mamm/ot/fsugw_result.hpp>
#include <string>

namespace mamm::ot {

const char* to_string(FsugwStatus status) {
  switch (status) {
    case FsugwStatus::Success:
      return "success";
    case FsugwStatus::NoConvergence:
      return "no_convergence";
    case FsugwStatus::NumericalIssue:
      return "numerical_issue";
    case FsugwStatus::InvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

template <typename Scalar>
std::string FsugwResult<Scalar>::brief_report() const {
  char buffer[512];
  if (status == FsugwStatus::InvalidInput) {
    std::snprintf(buffer, sizeof buffer, "fsugw: invalid_input: %s", message.c_str());
    return buffer;
  }
  std::snprintf(buffer, sizeof buffer,
                "fsugw %lldx%lld: %s, %d iterations, objective %.6e -> %.6e (gw %.4e, w %.4e, "
                "kl %.4e, entropy %.4e), step %.4g",
                static_cast<long long>(plan.rows()), static_cast<long long>(plan.cols()),
                to_string(status), iterations, initial.objective, final.objective, final.gw,
                final.w, final.kl, final.entropy, step);
  std::string line = buffer;
  if (status != FsugwStatus::Success && !message.empty()) line += ": " + message;
  return line;
}

template struct FsugwResult<float>;
template struct FsugwResult<double>;

}  // namespace mamm::ot
