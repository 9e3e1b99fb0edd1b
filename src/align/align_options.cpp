#include <algorithm>
#include <cmath>
#include <sstream>

#include "mamm/align/align.hpp"
#include "parallel/workers.hpp"

namespace mamm::align {

const char* to_string(Normalization n) { return n == Normalization::Max ? "max" : "mean"; }

const char* to_string(Schedule s) {
  switch (s) {
    case Schedule::Exact:
      return "exact";
    case Schedule::Library:
      return "library";
    case Schedule::Fast:
      break;
  }
  return "fast";
}

const char* to_string(Precision p) {
  switch (p) {
    case Precision::Single:
      return "single";
    case Precision::Double:
      return "double";
    case Precision::Auto:
      break;
  }
  return "auto";
}

std::optional<Normalization> parse_normalization(std::string_view t) {
  for (const auto n : {Normalization::Max, Normalization::Mean}) {
    if (t == to_string(n)) return n;
  }
  return std::nullopt;
}

std::optional<Schedule> parse_schedule(std::string_view t) {
  for (const auto s : {Schedule::Fast, Schedule::Exact, Schedule::Library}) {
    if (t == to_string(s)) return s;
  }
  return std::nullopt;
}

std::optional<Precision> parse_precision(std::string_view t) {
  for (const auto p : {Precision::Auto, Precision::Single, Precision::Double}) {
    if (t == to_string(p)) return p;
  }
  return std::nullopt;
}

const char* to_string(AlignStatus s) {
  switch (s) {
    case AlignStatus::Success:
      return "success";
    case AlignStatus::InvalidInput:
      return "invalid_input";
    case AlignStatus::Cancelled:
      return "cancelled";
    case AlignStatus::NumericalIssue:
      return "numerical_issue";
  }
  return "?";
}

std::string AlignOptions::validate() const {
  std::ostringstream msg;
  auto bad = [&](const std::string& text) { msg << (msg.tellp() > 0 ? "; " : "") << text; };
  if (!(alpha >= 0.0 && alpha <= 1.0))
    bad("alpha must be in [0, 1] (got " + std::to_string(alpha) + ")");
  if (!(lambda >= 0.0) || std::isnan(lambda))
    bad("lambda must be >= 0 (got " + std::to_string(lambda) + ")");
  if (!(epsilon > 0.0 && std::isfinite(epsilon)))
    bad("epsilon must be > 0 and finite (got " + std::to_string(epsilon) + ")");
  if (stages < 1 || stages > 12)
    bad("stages must be from 1 to 12 (got " + std::to_string(stages) + ")");
  if (rounds < 1 || rounds > 1000)
    bad("rounds must be from 1 to 1000 (got " + std::to_string(rounds) + ")");
  if (patch < 3 || patch > 61 || patch % 2 == 0)
    bad("patch must be odd, from 3 to 61 (got " + std::to_string(patch) + ")");
  if (solver_iterations < 1 || solver_iterations > 10000) {
    bad("solver_iterations must be from 1 to 10000 (got " + std::to_string(solver_iterations) +
        ")");
  }
  if (rank_x < 1 || rank_x > 256)
    bad("rank_x must be from 1 to 256 (got " + std::to_string(rank_x) + ")");
  if (rank_y < 1 || rank_y > 256)
    bad("rank_y must be from 1 to 256 (got " + std::to_string(rank_y) + ")");
  if (precision != Precision::Auto && precision != Precision::Single &&
      precision != Precision::Double) {
    bad("precision must be auto, single or double");
  }
  if (threads < 0 || threads > 64)
    bad("threads must be from 0 (one per core) to 64 (got " + std::to_string(threads) + ")");
  if (pca_dims < 1 || pca_dims > 1024)
    bad("pca_dims must be from 1 to 1024 (got " + std::to_string(pca_dims) + ")");
  if (library_budget < 200 || library_budget > 100000) {
    bad("library_budget must be from 200 to 100000 frames (got " + std::to_string(library_budget) +
        ")");
  }
  return msg.str();
}

int AlignOptions::thread_count() const {
  return threads > 0 ? threads : parallel::default_thread_count();
}

}  // namespace mamm::align
