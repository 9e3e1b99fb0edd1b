#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mamm/ot/solve_fsugw.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "fsugw_internal.hpp"
#include "parallel/workers.hpp"

namespace mamm::ot {
namespace {

using Eigen::Index;
using detail::Mat;
using detail::Vec;

std::string shape(Index rows, Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

// Appends every problem with the arguments to `problems`; the messages name the argument.
template <typename S>
void check_distances(const char* name, const Mat<S>& D, std::vector<std::string>& problems, bool values) {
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

using detail::Layout;

template <typename S>
std::string check_inputs(const Mat<S>& D_Y, const Mat<S>& D_X, const Mat<S>& C, const Vec<S>& a,
                         const Vec<S>& b, const FsugwOptions& options, const Mat<S>* initial_plan,
                         const PlanMask* mask, std::span<const FixedRow> fixed_rows,
                         Layout& layout) {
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

using detail::exp_or_zero;

// Sets entries the effective mask forbids to -infinity.
template <typename S>
void apply_mask(const Layout& layout, Mat<S>& logT) {
  if (!layout.masked) return;
  const S neg_inf = -std::numeric_limits<S>::infinity();
  for (Index k = 0; k < logT.cols(); ++k) {
    logT.col(k) = (layout.allow.col(k).array() != 0).select(logT.col(k), neg_inf);
  }
}

// Row KL projection in the log domain: logT <- logT - logsumexp_row(logT) + log a, T = exp(logT).
// `scratch` is an ny by nx buffer. Returns false on a non-finite row sum. When `change` is not
// null, it receives ||T_new - T_old||_F^2 and `norm` ||T_old||_F^2.
template <typename S>
bool project_rows(const Vec<S>& a, Mat<S>& logT, Mat<S>& T, Mat<S>& scratch, double* change,
                  double* norm, bool may_have_zeros = true) {
  const Index nx = logT.cols();
  const Vec<S> row_max = logT.rowwise().maxCoeff();
  if (!row_max.allFinite()) return false;
  Vec<S> row_sum = Vec<S>::Zero(logT.rows());
  for (Index k = 0; k < nx; ++k) {
    if (may_have_zeros) {
      scratch.col(k).array() = exp_or_zero((logT.col(k) - row_max).array());
    } else {
      scratch.col(k).array() = (logT.col(k) - row_max).array().exp();  // vectorised
    }
    row_sum += scratch.col(k);
  }
  const Vec<S> scale = a.cwiseQuotient(row_sum);
  const Vec<S> shift = a.array().log() - row_max.array() - row_sum.array().log();
  if (!shift.allFinite() || !scale.allFinite()) return false;
  double dd = 0, nn = 0;
  for (Index k = 0; k < nx; ++k) {
    logT.col(k) += shift;
    scratch.col(k).array() *= scale.array();
    if (change != nullptr) {
      dd += static_cast<double>((scratch.col(k) - T.col(k)).squaredNorm());
      nn += static_cast<double>(T.col(k).squaredNorm());
    }
    T.col(k) = scratch.col(k);
  }
  if (change != nullptr) *change = dd;
  if (norm != nullptr) *norm = nn;
  return true;
}

// Per-thread scratch of the fused step: one row block's exp(x - max).
template <typename S>
struct BlockScratch {
  Mat<S> eblock;
};

// Row blocks of the fused step (a fixed size: the result does not depend on the thread count).
constexpr Index kRowBlock = 32;
// Column chunks of the parallel GEMMs and column sums.
constexpr Index kColumnChunk = 64;

// One mirror step and the row projection, fused (ALGORITHM.md §3):
//   logT <- keep logT - step (row_term + col_term + gemm_weight G + c_weight C), masked entries at
//   -infinity; then logT <- logT - logsumexp_row(logT) + log a and T = exp(logT), computed as
//   exp(x - rowmax) a / rowsum so that rows sum to a to rounding.
// Rows are processed in blocks of 32 that stay in cache through all three passes, spread over the
// workers (each block is independent: row maxima and sums stay within it). G is the full
// #patches_y by #patches_x matrix (the low-rank path without a trace, solve_factored.cpp, never
// forms it). Each row's sums run over the columns in one fixed order. Returns false on a non-finite row; T is then partly updated and must not be used.
template <typename S>
bool fused_step(const Layout& layout, const Vec<S>& a, const Vec<S>& row_term, const Vec<S>& col_term,
                const Mat<S>& G, const Mat<S>* C, S keep, S step,
                S gemm_weight, S c_weight, bool may_have_zeros, Mat<S>& logT, Mat<S>& T,
                detail::Workers& workers, std::vector<BlockScratch<S>>& scratch) {
  const Index ny = logT.rows(), nx = logT.cols();
  const S neg_inf = -std::numeric_limits<S>::infinity();
  const int blocks = static_cast<int>((ny + kRowBlock - 1) / kRowBlock);
  std::atomic<bool> ok{true};
  workers.run(blocks, [&](int block, int thread) {
    Mat<S>& eblock = scratch[static_cast<size_t>(thread)].eblock;
    const Index r0 = block * kRowBlock;
    const Index n = std::min(kRowBlock, ny - r0);
    eblock.resize(n, nx);
    Eigen::Array<S, Eigen::Dynamic, 1> mx = Eigen::Array<S, Eigen::Dynamic, 1>::Constant(n, neg_inf);
    const auto rt = row_term.segment(r0, n).array();
    for (Index k = 0; k < nx; ++k) {  // pass 1: the mirror step, and each row's max
      auto x = logT.col(k).segment(r0, n).array();
      const Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, 1>> g(G.col(k).data() + r0, n);
      if (keep == S(0)) {
        x = -step * (rt + col_term(k) + gemm_weight * g);
      } else {
        x = keep * x - step * (rt + col_term(k) + gemm_weight * g);
      }
      if (C != nullptr) x -= (step * c_weight) * C->col(k).segment(r0, n).array();
      if (layout.masked) x = (layout.allow.col(k).segment(r0, n).array() != 0).select(x, neg_inf);
      mx = mx.max(x);
    }
    if (!mx.isFinite().all()) {
      ok = false;
      return;
    }
    Eigen::Array<S, Eigen::Dynamic, 1> sum = Eigen::Array<S, Eigen::Dynamic, 1>::Zero(n);
    for (Index k = 0; k < nx; ++k) {  // pass 2: exp(x - max), and the row sums
      auto e = eblock.col(k).array();
      const auto x = logT.col(k).segment(r0, n).array() - mx;
      if (may_have_zeros) {
        e = exp_or_zero(x);
      } else {
        e = x.exp();
      }
      sum += e;
    }
    const Eigen::Array<S, Eigen::Dynamic, 1> sh = a.segment(r0, n).array().log() - mx - sum.log();
    if (!sh.isFinite().all()) {
      ok = false;
      return;
    }
    const Eigen::Array<S, Eigen::Dynamic, 1> scale = a.segment(r0, n).array() / sum;
    for (Index k = 0; k < nx; ++k) {  // pass 3: T = exp(x - max) a / sum; logT projected
      logT.col(k).segment(r0, n).array() += sh;
      T.col(k).segment(r0, n).array() = eblock.col(k).array() * scale;
    }
  });
  return ok.load();
}

// out = A * B by chunks of kColumnChunk columns of B (and out), spread over the workers.
template <typename S, typename A, typename B>
void chunked_product(const A& lhs, const B& rhs, Mat<S>& out, detail::Workers& workers) {
  out.resize(lhs.rows(), rhs.cols());
  const Index n = rhs.cols();
  const int chunks = static_cast<int>((n + kColumnChunk - 1) / kColumnChunk);
  workers.run(chunks, [&](int c, int) {
    const Index c0 = c * kColumnChunk, w = std::min(kColumnChunk, n - c0);
    out.middleCols(c0, w).noalias() = lhs * rhs.middleCols(c0, w);
  });
}

// Balanced projection: log-domain Sinkhorn onto T 1 = a, T^T 1 = b of exp(logK). Overwrites logK
// by log T and T by the plan. Returns the number of iterations, -1 on a numerical failure; sets
// `converged` and `error` (||T^T 1 - b||_2 at the end).
template <typename S>
int sinkhorn_project(const Vec<S>& a, const Vec<S>& b, const Layout& layout,
                     const FsugwOptions& options, Mat<S>& logK, Mat<S>& T, bool& converged,
                     double& error) {
  const Index ny = logK.rows(), nx = logK.cols();
  const S neg_inf = -std::numeric_limits<S>::infinity();
  Vec<S> f = Vec<S>::Zero(ny), g = Vec<S>::Zero(nx);
  const Vec<S> log_a = a.array().log();
  Vec<S> column(ny), row_max(ny), row_sum(ny), lse(nx);
  std::vector<char> active(static_cast<size_t>(nx));
  for (Index k = 0; k < nx; ++k) {
    active[static_cast<size_t>(k)] = (b(k) > S(0) && layout.reachable[static_cast<size_t>(k)]);
  }
  converged = false;
  error = std::numeric_limits<double>::infinity();
  int it = 0;
  for (;; ++it) {
    // Column pass: g_k = log b_k - logsumexp_i(logK_ik + f_i); the plan before it has column sums
    // exp(g_k + lse_k), rows exact, so its error is measured for free.
    double err2 = 0;
    for (Index k = 0; k < nx; ++k) {
      if (!active[static_cast<size_t>(k)]) {
        lse(k) = 0;
        continue;
      }
      column = logK.col(k) + f;
      const S m = column.maxCoeff();
      lse(k) = m + std::log((column.array() - m).exp().sum());
      if (!std::isfinite(lse(k))) return -1;
      if (it > 0) {
        const double diff =
            std::exp(static_cast<double>(g(k) + lse(k))) - static_cast<double>(b(k));
        err2 += diff * diff;
      }
    }
    if (it > 0) {
      // Keep g of the last row pass, so the returned plan has exact rows (the hard marginal).
      error = std::sqrt(err2);
      if (error <= options.sinkhorn_tolerance) {
        converged = true;
        break;
      }
      if (it >= options.sinkhorn_iterations) break;
    }
    for (Index k = 0; k < nx; ++k) {
      g(k) = active[static_cast<size_t>(k)] ? S(std::log(b(k)) - lse(k)) : neg_inf;
    }
    // Row pass: f_i = log a_i - logsumexp_k(logK_ik + g_k).
    row_max.setConstant(neg_inf);
    for (Index k = 0; k < nx; ++k) {
      if (active[static_cast<size_t>(k)]) {
        row_max = row_max.cwiseMax(logK.col(k) + Vec<S>::Constant(ny, g(k)));
      }
    }
    if (!row_max.allFinite()) return -1;
    row_sum.setZero();
    for (Index k = 0; k < nx; ++k) {
      if (active[static_cast<size_t>(k)]) {
        row_sum.array() += (logK.col(k).array() + g(k) - row_max.array()).exp();
      }
    }
    f = log_a.array() - row_max.array() - row_sum.array().log();
    if (!f.allFinite()) return -1;
  }
  // log T = log K + f 1^T + 1 g^T.
  for (Index k = 0; k < nx; ++k) {
    if (!active[static_cast<size_t>(k)]) {
      logK.col(k).setConstant(neg_inf);
      T.col(k).setZero();
      continue;
    }
    logK.col(k).array() += f.array() + g(k);
    T.col(k).array() = exp_or_zero(logK.col(k).array());
  }
  return it;
}

// Terms of the current plan. G = D_Y T D_X, r = (D_Y.*D_Y) a, c = (D_X.*D_X) nu with the plan's
// own nu; mu = a (exact up to rounding after the row projection).
template <typename S>
FsugwTerms plan_terms(const Mat<S>& T, const Mat<S>& logT, const Mat<S>& G, const Mat<S>& C,
                      bool has_c, const Vec<S>& a, const Vec<S>& b, const Vec<S>& nu,
                      const Vec<S>& r, const Vec<S>& c, double kappa, const FsugwOptions& options) {
  FsugwTerms terms;
  double cross = 0, w = 0, tlogt = 0, mass = 0;
  for (Index k = 0; k < T.cols(); ++k) {
    cross += static_cast<double>(T.col(k).dot(G.col(k)));
    if (has_c) w += static_cast<double>(T.col(k).dot(C.col(k)));
    tlogt += static_cast<double>(
        (T.col(k).array() > S(0)).select(T.col(k).array() * logT.col(k).array(), S(0)).sum());
    mass += static_cast<double>(T.col(k).sum());
  }
  terms.gw = static_cast<double>(a.dot(r)) + static_cast<double>(nu.dot(c)) - 2.0 * cross;
  terms.w = w;
  for (Index k = 0; k < nu.size(); ++k) {
    const double n = static_cast<double>(nu(k)), bk = static_cast<double>(b(k));
    terms.kl += (n > 0 ? n * std::log(n / bk) : 0.0) - n + bk;
  }
  terms.entropy = mass - tlogt;
  const bool balanced = std::isinf(options.lambda);
  terms.objective = kappa * (options.alpha * terms.gw + (1.0 - options.alpha) * terms.w +
                             (balanced ? 0.0 : options.lambda * terms.kl)) -
                    options.epsilon * terms.entropy;
  return terms;
}

}  // namespace

template <typename Scalar>
FsugwResult<Scalar> solve_fsugw(const Mat<Scalar>& D_Y, const Mat<Scalar>& D_X,
                                const Mat<Scalar>& C, const Vec<Scalar>& a, const Vec<Scalar>& b,
                                const FsugwOptions& options, const Mat<Scalar>* initial_plan,
                                const PlanMask* mask, std::span<const FixedRow> fixed_rows,
                                const LowRankFactors<Scalar>* factors) {
  using S = Scalar;
  FsugwResult<S> result;
  Layout layout;
  result.message =
      check_inputs<S>(D_Y, D_X, C, a, b, options, initial_plan, mask, fixed_rows, layout);
  if (!result.message.empty()) {
    result.status = FsugwStatus::InvalidInput;
    return result;
  }
  const Index ny = layout.ny, nx = layout.nx;
  const bool balanced = std::isinf(options.lambda);
  const bool low_rank = factors != nullptr && factors->U_Y.rows() == ny && factors->W_Y.cols() == ny &&
                        factors->U_X.rows() == nx && factors->W_X.cols() == nx &&
                        factors->U_Y.cols() == factors->W_Y.rows() && factors->U_X.cols() == factors->W_X.rows();
  if (low_rank && !balanced && options.tolerance == 0 && !options.record_trace) {
    // The fast path: log T kept in factored form, one pass over the plan per iteration.
    detail::solve_factored<S>(D_Y, D_X, C, a, b, options, initial_plan, *factors, layout, result);
    return result;
  }
  const bool has_c = C.size() > 0;
  const bool use_c = has_c && options.alpha < 1.0;
  const detail::SmoothWeights<S> sw(options, ny);
  const double kappa = sw.kappa;
  result.kappa = kappa;
  const S eps = sw.eps;
  const S neg_inf = -std::numeric_limits<S>::infinity();

  // Initial plan: a b^T / sum(b) (or the warm start), masked, projected onto the rows.
  Mat<S> logT(ny, nx), T(ny, nx), scratch(ny, nx), G(ny, nx);
  if (initial_plan != nullptr) {
    logT = initial_plan->array().log();
  } else {
    const Vec<S> log_b = (b / b.sum()).array().log();
    for (Index k = 0; k < nx; ++k) logT.col(k) = a.array().log() + log_b(k);
  }
  apply_mask<S>(layout, logT);
  // Entries at log 0 = -infinity (masked, or zero in b or in the warm start) stay there; only then
  // does the row projection need the exact-zero exp, otherwise the vectorised one is used.
  const bool may_have_zeros = layout.masked || (b.array() == S(0)).any() ||
                              (initial_plan != nullptr && (initial_plan->array() == S(0)).any());
  T.setZero();
  if (!project_rows<S>(a, logT, T, scratch, nullptr, nullptr)) {
    result.status = FsugwStatus::NumericalIssue;
    result.message = "the initial plan could not be projected onto the row marginal";
    result.plan.resize(0, 0);
    return result;
  }

  const Mat<S> DX2 = D_X.cwiseAbs2();
  const Vec<S> r = D_Y.cwiseAbs2() * a;  // (D_Y .* D_Y) mu with mu = T 1 = a
  const Vec<S> log_b = b.array().log();
  Vec<S> nu(nx), c_true(nx), col_term(nx);
  const Vec<S> row_term = (sw.k_s * S(2) * sw.alpha) * r;
  const S gemm_weight = sw.gemm_weight;
  const S c_weight = sw.c_weight;
  std::vector<char> free_row(static_cast<size_t>(ny), 1);
  for (Index i = 0; i < ny; ++i)
    free_row[static_cast<size_t>(i)] = !layout.fixed[static_cast<size_t>(i)];
  bool any_free = std::find(free_row.begin(), free_row.end(), 1) != free_row.end();

  // Evaluates G = D_Y T D_X and the column marginal of the current plan.
  Mat<S> wt, wtu, uwtu;  // low-rank intermediates: r_Y x L_X, r_Y x r_X, L_Y x r_X
  // Below ~128k plan entries an iteration takes well under a millisecond and waking the workers
  // three times per iteration costs more than it saves: one thread then (the pieces, hence the
  // result, are the same either way).
  parallel::Lease lease(ny * nx >= (Index{1} << 17) ? options.threads : 1);
  detail::Workers& workers = lease.workers();
  std::vector<BlockScratch<S>> block_scratch(static_cast<size_t>(workers.threads()));
  auto evaluate = [&]() {
    {  // nu = T^T 1, column by column (each sum in one fixed order)
      const int chunks = static_cast<int>((nx + kColumnChunk - 1) / kColumnChunk);
      workers.run(chunks, [&](int c, int) {
        const Index c0 = c * kColumnChunk, w = std::min(kColumnChunk, nx - c0);
        nu.segment(c0, w) = T.middleCols(c0, w).colwise().sum().transpose();
      });
    }
    c_true.noalias() = DX2 * nu;
    if (low_rank) {
      chunked_product<S>(factors->W_Y, T, wt, workers);  // 2 r_Y L_Y L_X flops
      wtu.noalias() = wt * factors->U_X;                 // 2 r_Y L_X r_X
      uwtu.noalias() = factors->U_Y * wtu;               // 2 L_Y r_Y r_X
      chunked_product<S>(uwtu, factors->W_X, G, workers);  // 2 L_Y r_X L_X
    } else {
      chunked_product<S>(D_Y, T, scratch, workers);  // GEMM 1: 2 L_Y^2 L_X flops
      chunked_product<S>(scratch, D_X, G, workers);  // GEMM 2: 2 L_Y L_X^2 flops
    }
  };

  S step = 0;
  bool sinkhorn_failed = false;
  double sinkhorn_error = 0;
  int sinkhorn_failed_at = -1;
  FsugwStatus status = FsugwStatus::Success;
  std::string message;
  bool converged = false;
  Mat<S> last_good;
  // Fixed rows are one-hot through the mask already; make them exactly a_i (exp of the
  // projected logs is exact only up to rounding).
  auto pin_fixed_rows = [&]() {
    for (const FixedRow& f : fixed_rows) {
      T.row(f.row).setZero();
      T(f.row, f.column) = a(f.row);
      logT.row(f.row).setConstant(neg_inf);
      logT(f.row, f.column) = std::log(a(f.row));
    }
  };
  const bool fused = !balanced && options.tolerance == 0;
  for (int it = 0; it < options.iterations; ++it) {
    evaluate();
    if (options.record_trace) {
      const FsugwTerms terms = plan_terms<S>(T, logT, G, C, has_c, a, b, nu, r, c_true, kappa, options);
      if (it == 0) result.initial = terms;
      result.trace.push_back(terms.objective);
      if (!std::isfinite(terms.objective)) {
        status = FsugwStatus::NumericalIssue;
        message = "non-finite objective at iteration " + std::to_string(it);
        break;
      }
    }
    sw.column_terms(layout, options.gradient_marginal, DX2, b, log_b, nu, c_true, col_term);
    // smooth_ik = row_term_i + col_term_k + gemm_weight G_ik + c_weight C_ik.
    if (it == 0) {
      S range = S(-1);
      if (options.step_rule != StepRule::InverseEpsilon) {
        S lo = std::numeric_limits<S>::infinity(), hi = -lo;
        for (Index k = 0; k < nx; ++k) {
          for (Index i = 0; i < ny; ++i) {
            if (!free_row[static_cast<size_t>(i)]) continue;
            if (layout.masked && layout.allow(i, k) == 0) continue;
            S v = row_term(i) + col_term(k) + gemm_weight * G(i, k);
            if (use_c) v += c_weight * C(i, k);
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
        }
        if (any_free) range = hi - lo;
      }
      step = sw.first_step(options.step_rule, range);
      if (!(step > S(0)) || !std::isfinite(step)) {
        status = FsugwStatus::NumericalIssue;
        message = "the step size is not positive and finite";
        break;
      }
      result.step = static_cast<double>(step);
    }
    const S keep = S(1) - step * eps;  // contraction of the entropy, in [0, 1)
    if (fused) {
      // The fused path: no plan copy; a failure leaves no usable plan (status NumericalIssue).
      if (!fused_step<S>(layout, a, row_term, col_term, G, use_c ? &C : nullptr, keep, step, gemm_weight,
                         c_weight, may_have_zeros, logT, T, workers, block_scratch)) {
        last_good.resize(0, 0);
        status = FsugwStatus::NumericalIssue;
        message = "non-finite row log-sum-exp at iteration " + std::to_string(it);
        break;
      }
      pin_fixed_rows();
      result.iterations = it + 1;
      continue;
    }
    last_good = T;
    for (Index k = 0; k < nx; ++k) {
      auto x = logT.col(k).array();
      const S ck = col_term(k);
      if (keep == S(0)) {
        x = -step * (row_term.array() + ck + gemm_weight * G.col(k).array());
      } else {
        x = keep * x - step * (row_term.array() + ck + gemm_weight * G.col(k).array());
      }
      if (use_c) x -= (step * c_weight) * C.col(k).array();
    }
    apply_mask<S>(layout, logT);
    double change = 0, norm = 0;
    if (!balanced) {
      if (!project_rows<S>(a, logT, T, scratch, &change, &norm, may_have_zeros)) {
        status = FsugwStatus::NumericalIssue;
        message = "non-finite row log-sum-exp at iteration " + std::to_string(it);
        break;
      }
    } else {
      bool sk_converged = false;
      double sk_error = 0;
      const int sk = sinkhorn_project<S>(a, b, layout, options, logT, T, sk_converged, sk_error);
      if (sk < 0) {
        status = FsugwStatus::NumericalIssue;
        message = "non-finite Sinkhorn potential at iteration " + std::to_string(it);
        break;
      }
      result.sinkhorn_iterations += sk;
      if (!sk_converged && !sinkhorn_failed) {
        sinkhorn_failed = true;
        sinkhorn_failed_at = it;
        sinkhorn_error = sk_error;
      }
      change = static_cast<double>((T - last_good).squaredNorm());
      norm = static_cast<double>(last_good.squaredNorm());
    }
    // Fixed rows are one-hot through the mask already; make them exactly a_i (the balanced
    // path's exp(log K + f + g) is exact only up to rounding).
    pin_fixed_rows();
    result.iterations = it + 1;
    result.last_change = norm > 0 ? std::sqrt(change / norm) : 0.0;
    if (options.tolerance > 0 && result.last_change <= options.tolerance) {
      converged = true;
      break;
    }
  }

  if (status == FsugwStatus::NumericalIssue) {
    if (last_good.size() == 0 || !last_good.allFinite()) {
      result.plan.resize(0, 0);
    } else {
      result.plan = std::move(last_good);
    }
    result.status = status;
    result.message = message;
    return result;
  }
  evaluate();
  result.final = plan_terms<S>(T, logT, G, C, has_c, a, b, nu, r, c_true, kappa, options);
  result.trace.push_back(result.final.objective);
  if (!T.allFinite() || !std::isfinite(result.final.objective)) {
    result.status = FsugwStatus::NumericalIssue;
    result.message = "non-finite final plan or objective";
    result.plan = last_good.size() > 0 ? std::move(last_good) : Mat<S>();
    return result;
  }
  result.plan = std::move(T);
  if (sinkhorn_failed) {
    std::ostringstream out;
    out << "Sinkhorn did not reach sinkhorn_tolerance " << options.sinkhorn_tolerance << " within "
        << options.sinkhorn_iterations << " iterations at mirror step " << sinkhorn_failed_at
        << " (column error " << sinkhorn_error << ")";
    result.status = FsugwStatus::NoConvergence;
    result.message = out.str();
  } else if (options.tolerance > 0 && !converged) {
    std::ostringstream out;
    out << "relative plan change " << result.last_change << " above tolerance " << options.tolerance
        << " after " << result.iterations << " iterations";
    result.status = FsugwStatus::NoConvergence;
    result.message = out.str();
  } else {
    result.status = FsugwStatus::Success;
    result.message = converged ? "plan change below tolerance" : "ran every iteration";
  }
  return result;
}

// Both scalars are instantiated and tested (FloatAgreesWithDouble, FactoredPlan.*). The alignment
// pipeline calls float for the fast schedule (AlignOptions::precision auto) and double for the
// exact one; float halves the memory traffic over the plan and doubles the SIMD width.
template FsugwResult<float> solve_fsugw<float>(const Mat<float>&, const Mat<float>&,
                                               const Mat<float>&, const Vec<float>&,
                                               const Vec<float>&, const FsugwOptions&,
                                               const Mat<float>*, const PlanMask*,
                                               std::span<const FixedRow>,
                                               const LowRankFactors<float>*);
template FsugwResult<double> solve_fsugw<double>(const Mat<double>&, const Mat<double>&,
                                                 const Mat<double>&, const Vec<double>&,
                                                 const Vec<double>&, const FsugwOptions&,
                                                 const Mat<double>*, const PlanMask*,
                                                 std::span<const FixedRow>,
                                                 const LowRankFactors<double>*);

}  // namespace mamm::ot
