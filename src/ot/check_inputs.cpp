// The checks of solve_fsugw's arguments: shapes, values, options, the mask and the fixed rows.
#include "check_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace mamm::ot::detail {
namespace {

using Eigen::Index;

std::string shape(Index rows, Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

// Appends every problem with the arguments to `problems`; the messages name the argument.
template <typename S>
void check_distances(const char* name, const Mat<S>& D, std::vector<std::string>& problems,
                     bool values) {
  if (D.rows() != D.cols() || D.rows() == 0) {
    problems.push_back(std::string(name) + " must be square and non-empty (got " +
                       shape(D.rows(), D.cols()) + ")");
    return;
  }
  if (!values) return;
  // One pass over 64 x 64 tiles of the upper triangle and their mirrors (no temporary): finite,
  // smallest entry, largest magnitude, max |D - D^T|.
  constexpr Index kTile = 64;
  const Index n = D.rows();
  bool finite = true;
  S smallest = std::numeric_limits<S>::infinity(), scale = 0, asymmetry = 0;
  for (Index j0 = 0; j0 < n && finite; j0 += kTile) {
    const Index nj = std::min(kTile, n - j0);
    for (Index i0 = 0; i0 <= j0; i0 += kTile) {
      const Index ni = std::min(kTile, n - i0);
      const auto upper = D.block(i0, j0, ni, nj);
      const auto lower = D.block(j0, i0, nj, ni);
      if (!detail::all_finite(upper) || !detail::all_finite(lower)) {
        finite = false;
        break;
      }
      smallest = std::min({smallest, upper.minCoeff(), lower.minCoeff()});
      scale = std::max({scale, upper.cwiseAbs().maxCoeff(), lower.cwiseAbs().maxCoeff()});
      asymmetry = std::max(asymmetry, (upper - lower.transpose()).cwiseAbs().maxCoeff());
    }
  }
  if (!finite) {
    problems.push_back(std::string(name) + " has a NaN or infinite entry");
    return;
  }
  if (smallest < S(0)) problems.push_back(std::string(name) + " has a negative entry");
  if (asymmetry > std::sqrt(std::numeric_limits<S>::epsilon()) * scale) {
    std::ostringstream out;
    out << name << " must be symmetric (max |D - D^T| = " << asymmetry << ")";
    problems.push_back(out.str());
  }
}

// Appends a problem when D_<side> ~= U W does not fit: U must be n by r and W r by n, with r the
// columns of U. The messages name the factor and give the shape it needs and the one it has.
template <typename S>
void check_factors(const char* side, const char* n_name, const Mat<S>& U, const Mat<S>& W, Index n,
                   std::vector<std::string>& problems) {
  const std::string u = std::string("factors.U_") + side, w = std::string("factors.W_") + side;
  const std::string r = std::string("r_") + side;
  if (U.rows() != n) {
    problems.push_back(u + " must be " + shape(n, U.cols()) + " (" + n_name + " by " + r +
                       ", got " + shape(U.rows(), U.cols()) + ")");
  }
  if (W.rows() != U.cols() || W.cols() != n) {
    problems.push_back(w + " must be " + shape(U.cols(), n) + " (" + r + " by " + n_name + ", " +
                       r + " from " + u + "; got " + shape(W.rows(), W.cols()) + ")");
  }
}

}  // namespace

template <typename S>
std::string check_inputs(const Mat<S>& D_Y, const Mat<S>& D_X, const Mat<S>& C, const Vec<S>& a,
                         const Vec<S>& b, const FsugwOptions& options, const Mat<S>* initial_plan,
                         const PlanMask* mask, std::span<const FixedRow> fixed_rows,
                         const LowRankFactors<S>* factors, Layout& layout) {
  std::vector<std::string> problems;
  const std::string option_problems = options.validate();
  if (!option_problems.empty()) problems.push_back("options: " + option_problems);
  check_distances<S>("D_Y", D_Y, problems, options.check_distances);
  check_distances<S>("D_X", D_X, problems, options.check_distances);
  const Index ny = D_Y.rows(), nx = D_X.rows();
  layout.ny = ny;
  layout.nx = nx;
  const std::string plan_shape = shape(ny, nx);
  if (C.size() == 0) {
    if (!(options.alpha == 1.0)) {
      problems.push_back("C is empty but alpha < 1 needs a " + plan_shape + " cost");
    }
  } else if (C.rows() != ny || C.cols() != nx) {
    problems.push_back("C must be " + plan_shape + " (#patches_y x #patches_x, got " +
                       shape(C.rows(), C.cols()) + ")");
  } else if (!detail::all_finite(C)) {
    problems.push_back("C has a NaN or infinite entry");
  }
  bool a_ok = false, b_ok = false;
  if (a.size() != ny) {
    problems.push_back("a must have #patches_y = " + std::to_string(ny) + " entries (got " +
                       std::to_string(a.size()) + ")");
  } else if (!a.allFinite() || !(a.minCoeff() > S(0))) {
    problems.push_back("a must be positive and finite");
  } else {
    a_ok = true;
  }
  if (b.size() != nx) {
    problems.push_back("b must have #patches_x = " + std::to_string(nx) + " entries (got " +
                       std::to_string(b.size()) + ")");
  } else if (!b.allFinite() || b.minCoeff() < S(0) || !(b.sum() > S(0))) {
    problems.push_back("b must be nonnegative and finite, with a positive sum");
  } else {
    b_ok = true;
  }
  if (mask != nullptr && (mask->rows() != ny || mask->cols() != nx)) {
    problems.push_back("mask must be " + plan_shape + " (got " + shape(mask->rows(), mask->cols()) +
                       ")");
    mask = nullptr;
  }
  if (initial_plan != nullptr) {
    if (initial_plan->rows() != ny || initial_plan->cols() != nx) {
      problems.push_back("initial_plan must be " + plan_shape + " (got " +
                         shape(initial_plan->rows(), initial_plan->cols()) + ")");
      initial_plan = nullptr;
    } else if (!detail::all_finite(*initial_plan) || initial_plan->minCoeff() < S(0)) {
      problems.push_back("initial_plan must be nonnegative and finite");
      initial_plan = nullptr;
    }
  }
  if (factors != nullptr) {
    check_factors<S>("Y", "#patches_y", factors->U_Y, factors->W_Y, ny, problems);
    check_factors<S>("X", "#patches_x", factors->U_X, factors->W_X, nx, problems);
  }
  const bool shapes_ok = problems.empty() ||
                         (ny > 0 && nx > 0 && D_Y.rows() == D_Y.cols() && D_X.rows() == D_X.cols());
  layout.fixed.assign(static_cast<size_t>(std::max<Index>(ny, 0)), 0);
  for (size_t n = 0; n < fixed_rows.size(); ++n) {
    const FixedRow& f = fixed_rows[n];
    const std::string which = "fixed_rows[" + std::to_string(n) + "]";
    if (f.row < 0 || f.row >= ny || f.column < 0 || f.column >= nx) {
      problems.push_back(which + " = (" + std::to_string(f.row) + ", " + std::to_string(f.column) +
                         ") is outside the " + plan_shape + " plan");
      continue;
    }
    if (layout.fixed[static_cast<size_t>(f.row)]) {
      problems.push_back(which + " fixes row " + std::to_string(f.row) + " a second time");
      continue;
    }
    layout.fixed[static_cast<size_t>(f.row)] = 1;
    if (mask != nullptr && (*mask)(f.row, f.column) == 0) {
      problems.push_back(which + " fixes row " + std::to_string(f.row) + " to column " +
                         std::to_string(f.column) + ", which the mask forces to zero");
    }
  }
  if (!problems.empty() || !shapes_ok) {
    std::string joined;
    for (const std::string& p : problems) joined += (joined.empty() ? "" : "; ") + p;
    return joined;
  }

  // Effective mask.
  layout.masked = mask != nullptr || !fixed_rows.empty();
  if (layout.masked) {
    if (mask != nullptr) {
      layout.allow = *mask;
    } else {
      layout.allow.setOnes(ny, nx);
    }
    for (const FixedRow& f : fixed_rows) {
      layout.allow.row(f.row).setZero();
      layout.allow(f.row, f.column) = 1;
    }
    for (Index i = 0; i < ny; ++i) {
      bool any = false;
      for (Index k = 0; k < nx && !any; ++k) any = layout.allow(i, k) != 0;
      if (!any) problems.push_back("mask makes row " + std::to_string(i) + " all zero");
    }
  }
  const bool balanced = std::isinf(options.lambda);
  layout.reachable.assign(static_cast<size_t>(nx), 1);
  if (layout.masked) {
    for (Index k = 0; k < nx; ++k) {
      layout.reachable[static_cast<size_t>(k)] = layout.allow.col(k).any() ? 1 : 0;
    }
  }
  if (a_ok && b_ok) {
    for (Index k = 0; k < nx; ++k) {
      if (!balanced && layout.reachable[static_cast<size_t>(k)] && !(b(k) > S(0))) {
        problems.push_back("b[" + std::to_string(k) +
                           "] is 0 but the plan can reach that column (KL would be infinite); "
                           "mask the column or make b positive");
        break;
      }
    }
    if (balanced) {
      const double sa = static_cast<double>(a.sum()), sb = static_cast<double>(b.sum());
      if (std::abs(sa - sb) >
          std::sqrt(static_cast<double>(std::numeric_limits<S>::epsilon())) * std::max(sa, sb)) {
        std::ostringstream out;
        out << "balanced (lambda = infinity) needs sum(a) = sum(b) (got " << sa << " and " << sb
            << ")";
        problems.push_back(out.str());
      }
      // Every row must reach a column with positive b; fixed rows must fit into b.
      std::vector<double> fixed_mass(static_cast<size_t>(nx), 0.0);
      for (const FixedRow& f : fixed_rows) {
        fixed_mass[static_cast<size_t>(f.column)] += static_cast<double>(a(f.row));
      }
      for (Index k = 0; k < nx; ++k) {
        const double bk = static_cast<double>(b(k));
        if (fixed_mass[static_cast<size_t>(k)] > bk * (1.0 + 1e-9) + 1e-300) {
          std::ostringstream out;
          out << "fixed_rows put mass " << fixed_mass[static_cast<size_t>(k)] << " on column " << k
              << " but the balanced b[" << k << "] is " << bk;
          problems.push_back(out.str());
          break;
        }
      }
      for (Index i = 0; i < ny; ++i) {
        bool any = false;
        for (Index k = 0; k < nx && !any; ++k) {
          any = (!layout.masked || layout.allow(i, k) != 0) && b(k) > S(0);
        }
        if (!any) {
          problems.push_back("row " + std::to_string(i) +
                             " can reach no column with b > 0 (balanced is infeasible)");
          break;
        }
      }
      for (Index k = 0; k < nx; ++k) {
        if (b(k) > S(0) && !layout.reachable[static_cast<size_t>(k)]) {
          problems.push_back("column " + std::to_string(k) +
                             " has b > 0 but is masked for every row (balanced is infeasible)");
          break;
        }
      }
    }
  }
  if (initial_plan != nullptr && problems.empty()) {
    for (Index i = 0; i < ny; ++i) {
      if (layout.fixed[static_cast<size_t>(i)]) continue;
      double mass = 0;
      for (Index k = 0; k < nx; ++k) {
        if (!layout.masked || layout.allow(i, k) != 0)
          mass += static_cast<double>((*initial_plan)(i, k));
      }
      if (!(mass > 0)) {
        problems.push_back("initial_plan row " + std::to_string(i) +
                           " has no mass on the entries the mask allows");
        break;
      }
    }
  }
  std::string joined;
  for (const std::string& p : problems) joined += (joined.empty() ? "" : "; ") + p;
  return joined;
}

template std::string check_inputs<float>(const Mat<float>&, const Mat<float>&, const Mat<float>&,
                                         const Vec<float>&, const Vec<float>&, const FsugwOptions&,
                                         const Mat<float>*, const PlanMask*,
                                         std::span<const FixedRow>, const LowRankFactors<float>*,
                                         Layout&);
template std::string check_inputs<double>(const Mat<double>&, const Mat<double>&,
                                          const Mat<double>&, const Vec<double>&,
                                          const Vec<double>&, const FsugwOptions&,
                                          const Mat<double>*, const PlanMask*,
                                          std::span<const FixedRow>, const LowRankFactors<double>*,
                                          Layout&);

}  // namespace mamm::ot::detail
