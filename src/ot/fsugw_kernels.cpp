// The numerical kernels of the stored-log-T mirror descent (fsugw_kernels.hpp).
#include "fsugw_kernels.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "parallel/workers.hpp"

namespace mamm::ot::detail {
namespace {

using Eigen::Index;

// Row blocks of the fused step (a fixed size: the result does not depend on the thread count).
constexpr Index kRowBlock = 32;

}  // namespace

template <typename S>
void apply_mask(const Layout& layout, Mat<S>& logT) {
  if (!layout.masked) return;
  const S neg_inf = -std::numeric_limits<S>::infinity();
  for (Index k = 0; k < logT.cols(); ++k) {
    logT.col(k) = (layout.allow.col(k).array() != 0).select(logT.col(k), neg_inf);
  }
}

template <typename S>
bool project_rows(const Vec<S>& a, Mat<S>& logT, Mat<S>& T, Mat<S>& scratch, double* change,
                  double* norm, bool may_have_zeros) {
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

template <typename S>
bool fused_step(const Layout& layout, const Vec<S>& a, const Vec<S>& row_term,
                const Vec<S>& col_term, const Mat<S>& G, const Mat<S>* C, S keep, S step,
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
    Eigen::Array<S, Eigen::Dynamic, 1> mx =
        Eigen::Array<S, Eigen::Dynamic, 1>::Constant(n, neg_inf);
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

template <typename S>
void chunked_product(const Mat<S>& lhs, const Mat<S>& rhs, Mat<S>& out, Workers& workers) {
  out.resize(lhs.rows(), rhs.cols());
  const Index n = rhs.cols();
  const int chunks = static_cast<int>((n + kColumnChunk - 1) / kColumnChunk);
  workers.run(chunks, [&](int c, int) {
    const Index c0 = c * kColumnChunk, w = std::min(kColumnChunk, n - c0);
    out.middleCols(c0, w).noalias() = lhs * rhs.middleCols(c0, w);
  });
}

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

// Both scalars, as solve_fsugw.
template void apply_mask<float>(const Layout&, Mat<float>&);
template bool project_rows<float>(const Vec<float>&, Mat<float>&, Mat<float>&, Mat<float>&, double*,
                                  double*, bool);
template bool fused_step<float>(const Layout&, const Vec<float>&, const Vec<float>&,
                                const Vec<float>&, const Mat<float>&, const Mat<float>*, float,
                                float, float, float, bool, Mat<float>&, Mat<float>&, Workers&,
                                std::vector<BlockScratch<float>>&);
template void chunked_product<float>(const Mat<float>&, const Mat<float>&, Mat<float>&, Workers&);
template int sinkhorn_project<float>(const Vec<float>&, const Vec<float>&, const Layout&,
                                     const FsugwOptions&, Mat<float>&, Mat<float>&, bool&, double&);
template FsugwTerms plan_terms<float>(const Mat<float>&, const Mat<float>&, const Mat<float>&,
                                      const Mat<float>&, bool, const Vec<float>&, const Vec<float>&,
                                      const Vec<float>&, const Vec<float>&, const Vec<float>&,
                                      double, const FsugwOptions&);
template void apply_mask<double>(const Layout&, Mat<double>&);
template bool project_rows<double>(const Vec<double>&, Mat<double>&, Mat<double>&, Mat<double>&,
                                   double*, double*, bool);
template bool fused_step<double>(const Layout&, const Vec<double>&, const Vec<double>&,
                                 const Vec<double>&, const Mat<double>&, const Mat<double>*, double,
                                 double, double, double, bool, Mat<double>&, Mat<double>&, Workers&,
                                 std::vector<BlockScratch<double>>&);
template void chunked_product<double>(const Mat<double>&, const Mat<double>&, Mat<double>&,
                                      Workers&);
template int sinkhorn_project<double>(const Vec<double>&, const Vec<double>&, const Layout&,
                                      const FsugwOptions&, Mat<double>&, Mat<double>&, bool&,
                                      double&);
template FsugwTerms plan_terms<double>(const Mat<double>&, const Mat<double>&, const Mat<double>&,
                                       const Mat<double>&, bool, const Vec<double>&,
                                       const Vec<double>&, const Vec<double>&, const Vec<double>&,
                                       const Vec<double>&, double, const FsugwOptions&);

}  // namespace mamm::ot::detail
