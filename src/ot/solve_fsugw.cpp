// solve_fsugw: the checks (check_inputs.cpp), then the mirror-descent loop over the stored log T
// (kernels in fsugw_kernels.cpp), or the factored low-rank path (solve_factored.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <mamm/ot/solve_fsugw.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "check_inputs.hpp"
#include "fsugw_internal.hpp"
#include "fsugw_kernels.hpp"
#include "parallel/workers.hpp"

namespace mamm::ot {
namespace {

using detail::apply_mask;
using detail::BlockScratch;
using detail::check_inputs;
using detail::chunked_product;
using detail::fused_step;
using detail::kColumnChunk;
using detail::Layout;
using detail::Mat;
using detail::plan_terms;
using detail::project_rows;
using detail::sinkhorn_project;
using detail::Vec;
using Eigen::Index;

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
      check_inputs<S>(D_Y, D_X, C, a, b, options, initial_plan, mask, fixed_rows, factors, layout);
  if (!result.message.empty()) {
    result.status = FsugwStatus::InvalidInput;
    return result;
  }
  const Index ny = layout.ny, nx = layout.nx;
  const bool balanced = std::isinf(options.lambda);
  const bool low_rank = factors != nullptr;  // their shapes are checked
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
      chunked_product<S>(factors->W_Y, T, wt, workers);    // 2 r_Y L_Y L_X flops
      wtu.noalias() = wt * factors->U_X;                   // 2 r_Y L_X r_X
      uwtu.noalias() = factors->U_Y * wtu;                 // 2 L_Y r_Y r_X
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
      const FsugwTerms terms =
          plan_terms<S>(T, logT, G, C, has_c, a, b, nu, r, c_true, kappa, options);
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
      if (!fused_step<S>(layout, a, row_term, col_term, G, use_c ? &C : nullptr, keep, step,
                         gemm_weight, c_weight, may_have_zeros, logT, T, workers, block_scratch)) {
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
