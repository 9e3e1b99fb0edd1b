// Internal to ot/: the numerical kernels of the stored-log-T mirror descent (solve_fsugw.cpp):
// the mask, the row and Sinkhorn projections, the fused mirror step, the chunked products and the
// terms of a plan. Each is instantiated for float and double (fsugw_kernels.cpp).
#pragma once

#include <vector>

#include "fsugw_internal.hpp"

namespace mamm::ot::detail {

// Per-thread scratch of the fused step: one row block's exp(x - max).
template <typename S>
struct BlockScratch {
  Mat<S> eblock;
};

// Column chunks of the parallel GEMMs and column sums.
constexpr Eigen::Index kColumnChunk = 64;

// Sets entries the effective mask forbids to -infinity.
template <typename S>
void apply_mask(const Layout& layout, Mat<S>& logT);

// Row KL projection in the log domain: logT <- logT - logsumexp_row(logT) + log a, T = exp(logT).
// `scratch` is an ny by nx buffer. Returns false on a non-finite row sum. When `change` is not
// null, it receives ||T_new - T_old||_F^2 and `norm` ||T_old||_F^2.
template <typename S>
bool project_rows(const Vec<S>& a, Mat<S>& logT, Mat<S>& T, Mat<S>& scratch, double* change,
                  double* norm, bool may_have_zeros = true);

// One mirror step and the row projection, fused (ALGORITHM.md §3):
//   logT <- keep logT - step (row_term + col_term + gemm_weight G + c_weight C), masked entries at
//   -infinity; then logT <- logT - logsumexp_row(logT) + log a and T = exp(logT), computed as
//   exp(x - rowmax) a / rowsum so that rows sum to a to rounding.
// Rows are processed in blocks of 32 that stay in cache through all three passes, spread over the
// workers (each block is independent: row maxima and sums stay within it). G is the full
// #patches_y by #patches_x matrix (the low-rank path without a trace, solve_factored.cpp, never
// forms it). Each row's sums run over the columns in one fixed order. Returns false on a non-finite
// row; T is then partly updated and must not be used.
template <typename S>
bool fused_step(const Layout& layout, const Vec<S>& a, const Vec<S>& row_term,
                const Vec<S>& col_term, const Mat<S>& G, const Mat<S>* C, S keep, S step,
                S gemm_weight, S c_weight, bool may_have_zeros, Mat<S>& logT, Mat<S>& T,
                detail::Workers& workers, std::vector<BlockScratch<S>>& scratch);

// out = A * B by chunks of kColumnChunk columns of B (and out), spread over the workers.
template <typename S>
void chunked_product(const Mat<S>& lhs, const Mat<S>& rhs, Mat<S>& out, Workers& workers);

// Balanced projection: log-domain Sinkhorn onto T 1 = a, T^T 1 = b of exp(logK). Overwrites logK
// by log T and T by the plan. Returns the number of iterations, -1 on a numerical failure; sets
// `converged` and `error` (||T^T 1 - b||_2 at the end).
template <typename S>
int sinkhorn_project(const Vec<S>& a, const Vec<S>& b, const Layout& layout,
                     const FsugwOptions& options, Mat<S>& logK, Mat<S>& T, bool& converged,
                     double& error);

// Terms of the current plan. G = D_Y T D_X, r = (D_Y.*D_Y) a, c = (D_X.*D_X) nu with the plan's
// own nu; mu = a (exact up to rounding after the row projection).
template <typename S>
FsugwTerms plan_terms(const Mat<S>& T, const Mat<S>& logT, const Mat<S>& G, const Mat<S>& C,
                      bool has_c, const Vec<S>& a, const Vec<S>& b, const Vec<S>& nu,
                      const Vec<S>& r, const Vec<S>& c, double kappa, const FsugwOptions& options);

}  // namespace mamm::ot::detail
