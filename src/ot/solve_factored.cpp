// The low-rank mirror descent without a stored log T (factored_plan.hpp, ALGORITHM.md §3 and §8).
//
// Shapes: T, C, log(initial_plan) are L_Y x L_X (rows = control/output patches); U_Y L_Y x r_Y,
// W_Y r_Y x L_Y, U_X L_X x r_X, W_X r_X x L_X with D_Y ~= U_Y W_Y, D_X ~= U_X W_X. The state is
// g (L_X), A (L_Y x r_X), beta and gamma, with, on the entries the mask allows,
//
//   z = 1 g^T + A W_X + beta C + gamma log(initial_plan),   T = diag(a / rowsum(e)) e,  e = exp(z -
//   rowmax z).
//
// One mirror step (ALGORITHM.md §3) on log T = z + (row terms) is, row terms dropped because the
// row projection removes them:
//
//   g    <- (1 - s eps) g    - s kappa [2 alpha (D_X.*D_X) nu + lambda log(nu / b)]
//   A    <- (1 - s eps) A    + s 4 kappa alpha UG,   UG = U_Y (W_Y (T U_X))     (G = UG W_X)
//   beta <- (1 - s eps) beta - s kappa (1 - alpha),   gamma <- (1 - s eps) gamma
//
// so an iteration needs only nu = T^T 1 and T U_X from the plan: one pass over 64-row blocks that
// forms z in cache (one r_X-deep GEMM), takes the exp, and contracts it with U_X (another): 4 r_X
// flops and one exp per plan entry, reading C once; log T and T never travel through memory. The
// same arithmetic as the stored-log-T path up to rounding (tested against it).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "fsugw_internal.hpp"
#include "parallel/workers.hpp"
#include "pass_kernels.hpp"
#include "shifted_exp.hpp"

namespace mamm::ot {
namespace {
using detail::Mat;
using detail::Vec;
using Eigen::Index;
}  // namespace

namespace detail {
namespace {

// Row blocks of a pass: a fixed size, so the result does not depend on the thread count.
constexpr Index kBlock = 64;
}  // namespace
// Plans this large use the requested threads. One pass is one hand-off to the workers, who poll
// for 50 microseconds before they sleep, so back-to-back passes of a solve find them awake. At
// 1 << 15 the first four stages of a 300 x 300 sketch (65^2 to 167^2 patches) ran on one thread,
// 0.146 -> 0.125 s in process at 1 << 12 (docs/speed.md step 29). Since the pass's own products
// (step 31) and the short last blocks (step 33), a 65 x 65 solve is faster on one thread (2.6
// against 3.1 ns an entry and pass, bench_fsugw --factored), 90 x 90 even and 123 x 123 faster on
// two (1.9 against 1.6): from 1 << 13. The blocks are fixed, so the plan does not depend on it.
constexpr Index kThreadedEntries = Index{1} << 13;
namespace {

template <typename S>
struct PassScratch {
  Mat<S> z;   // block rows x L_X: z, then exp(z - max)
  Mat<S> pu;  // block rows x r_X
  Mat<S> ab;  // block rows x r_X: the block's rows of A = U_Y B
};

// What a pass reads besides the state.
template <typename S>
struct PassInputs {
  const Layout* layout = nullptr;
  const Vec<S>* a = nullptr;
  const Mat<S>* W_X = nullptr;   // r_X x L_X
  const Mat<S>* U_X = nullptr;   // L_X x r_X
  const Mat<S>* U_Xt = nullptr;  // U_X transposed (r_X x L_X), for product (null: no marginals)
  const Mat<S>* C = nullptr;     // the cost in z (null: beta is not used)
  const Mat<S>* L0 = nullptr;    // log(initial_plan) (null: gamma is not used)
  bool may_have_zeros = true;    // an entry of z may be -infinity
  // The solver's form of A: A = U_Y B (every step adds a multiple of UG = U_Y (W_Y T U_X) to A,
  // which starts at 0), each block forming its rows U_Y[rows] B and, with marginals, its share
  // W_Y[:, rows] (T U_X)[rows] of M = W_Y T U_X. Null: A is read from the state
  // (plan_from_factors).
  const Mat<S>* U_Y = nullptr;  // L_Y x r_Y
  const Mat<S>* W_Y = nullptr;  // r_Y x L_Y
  const Mat<S>* B = nullptr;    // r_Y x r_X
};

// What a pass produces. With `marginals` (inputs with U_Y, W_Y and B), nu_part (L_X x blocks) =
// each block's column sums and M_part (r_Y x r_X blocks) = each block's W_Y[:, rows] (T U_X)[rows];
// with `plan`, T itself; with `terms` (and `plan`), Q = T W_X^T
// (L_Y x r_X) and per block (sum T C, sum T log T, sum T) in `sums` (3 x blocks), for the final
// terms.
template <typename S>
struct PassOutputs {
  bool marginals = true, terms = true;
  Mat<S> nu_part, M_part;
  Mat<S>* plan = nullptr;
  const Mat<S>* C_terms = nullptr;  // the cost of the terms' <C, T> (may differ from the z cost)
  Mat<S> Q;
  Eigen::MatrixXd sums;
};

int block_count(Index ny) { return static_cast<int>((ny + kBlock - 1) / kBlock); }

// Forms z for rows r0 .. r0+n-1 into `z` (n x L_X), masked entries at -infinity, and turns it
// into e = exp(z - rowmax) with its row sums, column by column with N = n rows known at compile
// time for full blocks (the columns are then unrolled packets). Returns false when a row has no
// finite entry. With `xe`, also xe_i = sum_k e_ik x_ik, x = z - rowmax (shifted_exp.hpp).
template <int N, typename S>
bool exp_block(const PassInputs<S>& in, const FactoredPlan<S>& st, Index r0, Index n, Mat<S>& z,
               Mat<S>& ab, Vec<S>& sum, Vec<S>* xe) {
  using Col = Eigen::Array<S, N, 1>;
  using ColMap = Eigen::Map<Col>;
  using ConstColMap = Eigen::Map<const Col>;
  const S neg_inf = -std::numeric_limits<S>::infinity();
  const Index nx = z.cols(), ny = in.layout->ny;
  const S* C = in.C != nullptr && st.beta != S(0) ? in.C->data() + r0 : nullptr;
  const S* L0 = in.L0 != nullptr && st.gamma > S(0) ? in.L0->data() + r0 : nullptr;
  const bool masked = in.layout->masked;
  const std::uint8_t* allow = masked ? in.layout->allow.data() + r0 : nullptr;
  Col mx = Col::Constant(n, neg_inf);
  if constexpr (N != Eigen::Dynamic) {
    // Full blocks: z and its row maxima in one register-tiled pass (pass_kernels.hpp).
    // The block's rows of A, N x r_X contiguous (form_z's layout).
    if (in.B != nullptr) {  // U_Y[rows] B, r_Y deep (product: B(l, j) at j r_Y + l)
      const Index ry = in.B->rows(), rx = in.B->cols();
      ab.resize(N, rx);
      product<S>(N, in.U_Y->data() + r0, ny, in.B->data(), 1, ry, rx, ry, ab.data());
    } else {
      ab = st.A.middleRows(r0, n);
    }
    ZTerms<S> t;
    t.g = st.g.data();
    t.C = C;
    t.beta = st.beta;
    t.L0 = L0;
    t.gamma = st.gamma;
    t.allow = allow;
    t.ld = ny;
    form_z<N, S>(ab.data(), in.W_X->data(), in.W_X->rows(), nx, t, z.data(), mx.data());
  } else {
    if (in.B != nullptr) {
      ab.noalias() = in.U_Y->middleRows(r0, n) * (*in.B);
      z.noalias() = ab * (*in.W_X);
    } else {
      z.noalias() = st.A.middleRows(r0, n) * (*in.W_X);
    }
    for (Index k = 0; k < nx; ++k) {  // z += g_k + beta C + gamma L0, masked; the running row max
      ColMap zc(z.col(k).data(), n);
      zc += st.g(k);
      if (C != nullptr) zc += st.beta * ConstColMap(C + k * ny, n);
      if (L0 != nullptr) zc += st.gamma * ConstColMap(L0 + k * ny, n);
      if (masked) {  // a plain loop (Eigen's select is not vectorised; this one is)
        S* zp = zc.data();
        const std::uint8_t* ap = allow + k * ny;
        for (Index j = 0; j < n; ++j) zp[j] = ap[j] != 0 ? zp[j] : neg_inf;
      }
      mx = mx.max(zc);
    }
  }
  if (!mx.isFinite().all()) return false;
  Col acc = Col::Zero(n);
  if (xe != nullptr) xe->setZero(n);
  for (Index k = 0; k < nx; ++k) {
    shifted_exp(z.col(k).data(), mx.data(), acc.data(), n, in.may_have_zeros,
                xe != nullptr ? xe->data() : nullptr);
  }
  sum = acc.matrix();
  return true;
}

// The fixed block sizes of a pass: 16, 32, 48 and 64 rows where they are whole pairs of packets.
template <typename S>
constexpr bool is_fixed_rows(Index rows) {
  return rows >= 16 && rows <= kBlock && rows % 16 == 0 && whole_packet_pairs<S>(rows);
}

// The rows a block of n rows (the last block: n <= kBlock) is formed with: the shortest fixed
// size that holds n and fits in the plan's ny rows, else n (the dynamic-size code).
template <typename S>
Index fixed_rows_for(Index n, Index ny) {
  for (Index f = 16; f <= kBlock; f += 16) {
    if (f >= n && f <= ny && is_fixed_rows<S>(f)) return f;
  }
  return n;
}

// exp_block with the rows fixed at compile time where `rows` is one of the fixed sizes.
template <typename S>
bool exp_block_rows(Index rows, const PassInputs<S>& in, const FactoredPlan<S>& st, Index r0,
                    Mat<S>& z, Mat<S>& ab, Vec<S>& sum, Vec<S>* xe) {
  if constexpr (is_fixed_rows<S>(64)) {
    if (rows == 64) return exp_block<64>(in, st, r0, rows, z, ab, sum, xe);
  }
  if constexpr (is_fixed_rows<S>(48)) {
    if (rows == 48) return exp_block<48>(in, st, r0, rows, z, ab, sum, xe);
  }
  if constexpr (is_fixed_rows<S>(32)) {
    if (rows == 32) return exp_block<32>(in, st, r0, rows, z, ab, sum, xe);
  }
  if constexpr (is_fixed_rows<S>(16)) {
    if (rows == 16) return exp_block<16>(in, st, r0, rows, z, ab, sum, xe);
  }
  return exp_block<Eigen::Dynamic>(in, st, r0, rows, z, ab, sum, xe);
}

// One pass over the plan of state `st`. Returns false when a row has no finite entry or a sum
// is not finite (the caller reports a NumericalIssue).
template <typename S>
bool plan_pass(const PassInputs<S>& in, const FactoredPlan<S>& st, PassOutputs<S>& out,
               Workers& workers, std::vector<PassScratch<S>>& scratch) {
  const Index ny = in.layout->ny, nx = in.layout->nx, r = in.W_X->rows();
  const int blocks = block_count(ny);
  if (out.marginals) {
    out.M_part.resize(in.W_Y->rows(), r * blocks);
    out.nu_part.resize(nx, blocks);
  }
  const bool final_pass = out.plan != nullptr, terms = final_pass && out.terms;
  if (final_pass) out.plan->resize(ny, nx);
  if (terms) {
    out.Q.resize(ny, r);
    out.sums.setZero(3, blocks);
  }
  std::atomic<bool> ok{true};
  workers.run(blocks, [&](int block, int thread) {
    PassScratch<S>& sc = scratch[static_cast<size_t>(thread)];
    const Index r0 = block * kBlock, n = std::min(kBlock, ny - r0);
    // A short last block is formed as the shortest fixed-size block (16, 32, 48 or 64 rows: whole
    // pairs of packets) that holds it and ends at the last row (the fixed-size code is 3x faster
    // per entry than the dynamic one); its first rows, which the block before owns, are dropped.
    // Every entry's arithmetic is the same in any of them (pass_kernels.hpp).
    const Index fn = fixed_rows_for<S>(n, ny), f0 = fn > n ? ny - fn : r0;
    Mat<S>& z_full = sc.z;
    z_full.resize(fn, nx);
    Vec<S> sum_full, xe_full;
    Vec<S>* want_xe = terms ? &xe_full : nullptr;
    if (!exp_block_rows(fn, in, st, f0, z_full, sc.ab, sum_full, want_xe)) {
      ok = false;
      return;
    }
    const auto z = z_full.bottomRows(n);
    const auto sum = sum_full.tail(n);
    const Vec<S> w = in.a->segment(r0, n).cwiseQuotient(sum);
    if (!w.allFinite()) {
      ok = false;
      return;
    }
    if (out.marginals) {
      if (is_fixed_rows<S>(fn) && in.U_Xt != nullptr) {  // e U_X over the block (product)
        sc.pu.resize(fn, r);
        product<S>(fn, z_full.data(), fn, in.U_Xt->data(), r, 1, r, nx, sc.pu.data());
        if (n < fn) sc.pu = sc.pu.bottomRows(n).eval();
      } else {
        sc.pu.noalias() = z * (*in.U_X);
      }
      sc.pu = w.asDiagonal() * sc.pu;  // (T U_X)[rows]
      const Index ry = in.W_Y->rows();
      if (whole_packet_pairs<S>(ry)) {  // W_Y[:, rows] (T U_X)[rows], n deep (product)
        product<S>(ry, in.W_Y->data() + r0 * ry, ry, sc.pu.data(), 1, n, r, n,
                   out.M_part.data() + block * r * ry);
      } else {
        out.M_part.middleCols(block * r, r).noalias() = in.W_Y->middleCols(r0, n) * sc.pu;
      }
      out.nu_part.col(block).noalias() = z.transpose() * w;
    }
    if (!final_pass) return;
    auto T = out.plan->middleRows(r0, n);
    T.noalias() = w.asDiagonal() * z;
    if (terms) {
      if (is_fixed_rows<S>(fn)) {  // e W_X^T: W_X's column k is row k of W_X^T
        sc.pu.resize(fn, r);
        product<S>(fn, z_full.data(), fn, in.W_X->data(), r, 1, r, nx, sc.pu.data());
        if (n < fn) sc.pu = sc.pu.bottomRows(n).eval();
      } else {
        sc.pu.noalias() = z * in.W_X->transpose();
      }
      out.Q.middleRows(r0, n).noalias() = w.asDiagonal() * sc.pu;
      // T = w e with e = exp(x): sum_k T log T = w (log(w) rowsum(e) + sum_k e x), no log per
      // entry; sum_k T = w rowsum(e).
      double tc = 0, tlogt = 0, mass = 0;
      if (out.C_terms != nullptr) {
        for (Index k = 0; k < nx; ++k)
          tc += static_cast<double>(T.col(k).dot(out.C_terms->col(k).segment(r0, n)));
      }
      for (Index i = 0; i < n; ++i) {
        const double wi = static_cast<double>(w(i)), si = static_cast<double>(sum(i));
        if (!(wi > 0.0)) continue;
        tlogt += wi * (std::log(wi) * si + static_cast<double>(xe_full(fn - n + i)));
        mass += wi * si;
      }
      out.sums(0, block) = tc;
      out.sums(1, block) = tlogt;
      out.sums(2, block) = mass;
    }
  });
  return ok.load();
}

// Range (max - min) of smooth = row_term 1^T + 1 col_term^T + gemm_weight UG W_X + c_weight C over
// the free entries the mask allows (the first step's size, ALGORITHM.md §3), UG = U_Y M. -1 when
// there is none.
template <typename S>
S smooth_range(const PassInputs<S>& in, const Mat<S>& M, const Vec<S>& row_term,
               const Vec<S>& col_term, S gemm_weight, S c_weight, const Mat<S>* C, Workers& workers,
               std::vector<PassScratch<S>>& scratch) {
  const Layout& layout = *in.layout;
  const Index ny = layout.ny;
  const int blocks = block_count(ny);
  std::vector<S> lo(static_cast<size_t>(blocks), std::numeric_limits<S>::infinity());
  std::vector<S> hi(static_cast<size_t>(blocks), -std::numeric_limits<S>::infinity());
  workers.run(blocks, [&](int block, int thread) {
    Mat<S>& v = scratch[static_cast<size_t>(thread)].z;
    Mat<S>& ug = scratch[static_cast<size_t>(thread)].ab;
    const Index r0 = block * kBlock, n = std::min(kBlock, ny - r0);
    ug.noalias() = in.U_Y->middleRows(r0, n) * M;
    v.noalias() = gemm_weight * ug * (*in.W_X);
    v.colwise() += row_term.segment(r0, n);
    v.rowwise() += col_term.transpose();
    if (C != nullptr) v.noalias() += c_weight * C->middleRows(r0, n);
    S l = lo[static_cast<size_t>(block)], h = hi[static_cast<size_t>(block)];
    if (!layout.masked) {  // no mask and no fixed rows: every entry counts
      l = v.minCoeff();
      h = v.maxCoeff();
    } else {
      for (Index k = 0; k < v.cols(); ++k) {
        for (Index i = 0; i < n; ++i) {
          if (layout.fixed[static_cast<size_t>(r0 + i)] || layout.allow(r0 + i, k) == 0) continue;
          l = std::min(l, v(i, k));
          h = std::max(h, v(i, k));
        }
      }
    }
    lo[static_cast<size_t>(block)] = l;
    hi[static_cast<size_t>(block)] = h;
  });
  const S l = *std::min_element(lo.begin(), lo.end()), h = *std::max_element(hi.begin(), hi.end());
  return h >= l ? h - l : S(-1);
}

}  // namespace

template <typename S>
void solve_factored(const Mat<S>& D_Y, const Mat<S>& D_X, const Mat<S>& C, const Vec<S>& a,
                    const Vec<S>& b, const FsugwOptions& options, const Mat<S>* initial_plan,
                    const LowRankFactors<S>& factors, const Layout& layout,
                    FsugwResult<S>& result) {
  const Index ny = layout.ny, nx = layout.nx, rank_x = factors.U_X.cols();
  const bool has_c = C.size() > 0;
  const bool use_c = has_c && options.alpha < 1.0;
  const SmoothWeights<S> sw(options, ny);
  const double kappa = sw.kappa;
  result.kappa = kappa;
  const S eps = sw.eps;

  const Mat<S> DX2 = D_X.cwiseAbs2();
  parallel::Lease lease(ny * nx >= kThreadedEntries ? options.threads : 1);
  Workers& workers = lease.workers();
  // r = (D_Y .* D_Y) mu with mu = T 1 = a, by row blocks on the workers, each summed over the
  // columns in order (no temporary; the same sums for any thread count).
  Vec<S> r(ny);
  workers.run(block_count(ny), [&](int block, int) {
    const Index r0 = block * kBlock, rows = std::min(kBlock, ny - r0);
    Vec<S> acc = Vec<S>::Zero(rows);
    for (Index j = 0; j < ny; ++j) acc += a(j) * D_Y.col(j).segment(r0, rows).cwiseAbs2();
    r.segment(r0, rows) = acc;
  });
  const Vec<S> row_term = (sw.k_s * S(2) * sw.alpha) * r;
  const Vec<S> log_b = b.array().log();
  const S gemm_weight = sw.gemm_weight;
  const S c_weight = sw.c_weight;

  Mat<S> L0;
  if (initial_plan != nullptr) L0 = initial_plan->array().log();
  PassInputs<S> in;
  in.layout = &layout;
  in.a = &a;
  in.W_X = &factors.W_X;
  in.U_X = &factors.U_X;
  const Mat<S> U_Xt = factors.U_X.transpose();
  in.U_Xt = &U_Xt;
  in.C = use_c ? &C : nullptr;
  in.L0 = initial_plan != nullptr ? &L0 : nullptr;
  in.may_have_zeros = layout.masked || (b.array() == S(0)).any() ||
                      (initial_plan != nullptr && (initial_plan->array() == S(0)).any());
  const Index rank_y = factors.U_Y.cols();
  Mat<S> B = Mat<S>::Zero(rank_y, rank_x);  // A = U_Y B (PassInputs::B)
  in.U_Y = &factors.U_Y;
  in.W_Y = &factors.W_Y;
  in.B = &B;

  // The start: a b^T / sum(b), or the warm start, masked and projected onto the rows.
  FactoredPlan<S> st;
  if (initial_plan != nullptr) {
    st.g = Vec<S>::Zero(nx);
    st.gamma = S(1);
  } else {
    st.g = (b / b.sum()).array().log();
  }

  std::vector<PassScratch<S>> scratch(static_cast<size_t>(workers.threads()));
  PassOutputs<S> out;
  Mat<S> plan;
  auto fail = [&](const std::string& m) {
    result.status = FsugwStatus::NumericalIssue;
    result.message = m;
    result.plan.resize(0, 0);
  };
  const int n = options.iterations;
  if (n == 0) out.plan = &plan, out.C_terms = has_c ? &C : nullptr;
  if (n > 0 && !layout.masked && initial_plan == nullptr) {
    // The start a b^T / sum(b) is already on the rows: T U_X = a (b^T U_X) / sum(b) and
    // T^T 1 = sum(a) b / sum(b) directly, without a pass over the plan.
    const Vec<S> b_hat = b / b.sum();
    out.M_part = (factors.W_Y * a) * (b_hat.transpose() * factors.U_X);  // W_Y (T U_X)
    out.nu_part = Mat<S>::Zero(nx, 1);
    out.nu_part.col(0) = a.sum() * b_hat;
  } else if (!plan_pass(in, st, out, workers, scratch)) {
    fail("the initial plan could not be projected onto the row marginal");
    return;
  }
  Vec<S> nu(nx), c_true(nx), col_term(nx);
  Mat<S> M(rank_y, rank_x);  // W_Y T U_X: G ~= UG W_X with UG = U_Y M
  auto marginal_terms = [&]() {
    nu = out.nu_part.rowwise().sum();
    M = out.M_part.leftCols(rank_x);
    for (Index p = 1; p * rank_x < out.M_part.cols(); ++p)
      M += out.M_part.middleCols(p * rank_x, rank_x);
  };
  // c_true = (D_X .* D_X) nu by row blocks on the workers (the same sums for any thread count).
  auto dx2_times = [&](const Vec<S>& v, Vec<S>& out_v) {
    out_v.resize(nx);
    workers.run(block_count(nx), [&](int block, int) {
      const Index r0 = block * kBlock, h = std::min(kBlock, nx - r0);
      out_v.segment(r0, h).noalias() = DX2.middleRows(r0, h) * v;
    });
  };
  S step = 0;
  for (int it = 0; it < n; ++it) {
    marginal_terms();
    dx2_times(nu, c_true);
    sw.column_terms(layout, options.gradient_marginal, DX2, b, log_b, nu, c_true, col_term);
    if (it == 0) {
      const S range = options.step_rule == StepRule::InverseEpsilon
                          ? S(-1)
                          : smooth_range(in, M, row_term, col_term, gemm_weight, c_weight,
                                         use_c ? &C : nullptr, workers, scratch);
      step = sw.first_step(options.step_rule, range);
      if (!(step > S(0)) || !std::isfinite(step)) {
        fail("the step size is not positive and finite");
        return;
      }
      result.step = static_cast<double>(step);
    }
    const S keep = S(1) - step * eps;  // contraction of the entropy, in [0, 1)
    if (keep == S(0)) {
      st.g = -step * col_term;
      B = (-step * gemm_weight) * M;
      st.beta = -step * c_weight;
    } else {
      st.g = keep * st.g - step * col_term;
      B = keep * B - (step * gemm_weight) * M;
      st.beta = keep * st.beta - step * c_weight;
    }
    st.gamma *= keep;
    // An overflow in the step is reported as such, from the few hundred numbers of g and B,
    // before it reaches the pass.
    if (!all_finite(st.g) || !all_finite(B) || !std::isfinite(st.beta) ||
        !std::isfinite(st.gamma)) {
      fail("non-finite mirror-descent state at iteration " + std::to_string(it));
      return;
    }
    if (it == n - 1) out.plan = &plan, out.C_terms = has_c ? &C : nullptr;
    if (!plan_pass(in, st, out, workers, scratch)) {
      fail("non-finite row log-sum-exp at iteration " + std::to_string(it));
      return;
    }
    result.iterations = it + 1;
  }

  // Terms of the returned plan: G = UG W_X of this plan, so <T, G> = sum (UG .* (T W_X^T)).
  marginal_terms();
  FsugwTerms& terms = result.final;
  dx2_times(nu, c_true);
  const Eigen::VectorXd sums = out.sums.rowwise().sum();
  const Mat<S> UG = factors.U_Y * M;
  const double cross =
      (UG.template cast<double>().array() * out.Q.template cast<double>().array()).sum();
  terms.gw = static_cast<double>(a.dot(r)) + static_cast<double>(nu.dot(c_true)) - 2.0 * cross;
  terms.w = sums(0);
  for (Index k = 0; k < nx; ++k) {
    const double nk = static_cast<double>(nu(k)), bk = static_cast<double>(b(k));
    terms.kl += (nk > 0 ? nk * std::log(nk / bk) : 0.0) - nk + bk;
  }
  terms.entropy = sums(2) - sums(1);
  terms.objective = kappa * (options.alpha * terms.gw + (1.0 - options.alpha) * terms.w +
                             options.lambda * terms.kl) -
                    options.epsilon * terms.entropy;
  result.trace.push_back(terms.objective);
  if (!all_finite(plan) || !std::isfinite(terms.objective)) {
    fail("non-finite final plan or objective");
    return;
  }
  result.plan = std::move(plan);
  st.A = factors.U_Y * B;  // the public form (FactoredPlan::A)
  result.factored = std::move(st);
  result.status = FsugwStatus::Success;
  result.message = "ran every iteration";
}

template void solve_factored<float>(const Mat<float>&, const Mat<float>&, const Mat<float>&,
                                    const Vec<float>&, const Vec<float>&, const FsugwOptions&,
                                    const Mat<float>*, const LowRankFactors<float>&, const Layout&,
                                    FsugwResult<float>&);
template void solve_factored<double>(const Mat<double>&, const Mat<double>&, const Mat<double>&,
                                     const Vec<double>&, const Vec<double>&, const FsugwOptions&,
                                     const Mat<double>*, const LowRankFactors<double>&,
                                     const Layout&, FsugwResult<double>&);

}  // namespace detail

template <typename S>
Mat<S> plan_from_factors(const FactoredPlan<S>& factored, const Mat<S>& W_X, const Mat<S>& C,
                         const Vec<S>& a, const Mat<S>* initial_plan, const PlanMask* mask,
                         std::span<const FixedRow> fixed_rows, int threads) {
  using detail::Layout;
  const Index ny = factored.A.rows(), nx = factored.g.size();
  const bool shapes_ok =
      !factored.empty() && W_X.cols() == nx && W_X.rows() == factored.A.cols() && a.size() == ny &&
      (factored.beta == S(0) || (C.rows() == ny && C.cols() == nx)) &&
      (factored.gamma == S(0) ||
       (initial_plan != nullptr && initial_plan->rows() == ny && initial_plan->cols() == nx)) &&
      (mask == nullptr || (mask->rows() == ny && mask->cols() == nx));
  if (!shapes_ok) return {};
  Layout layout;
  layout.ny = ny;
  layout.nx = nx;
  layout.fixed.assign(static_cast<size_t>(ny), 0);
  layout.masked = mask != nullptr || !fixed_rows.empty();
  if (layout.masked) {
    layout.allow = mask != nullptr ? *mask : PlanMask::Ones(ny, nx);
    for (const FixedRow& f : fixed_rows) {
      if (f.row < 0 || f.row >= ny || f.column < 0 || f.column >= nx) return {};
      layout.fixed[static_cast<size_t>(f.row)] = 1;
      layout.allow.row(f.row).setZero();
      layout.allow(f.row, f.column) = 1;
    }
  }
  Mat<S> L0;
  if (factored.gamma > S(0)) L0 = initial_plan->array().log();
  detail::PassInputs<S> in;
  in.layout = &layout;
  in.a = &a;
  in.W_X = &W_X;
  in.C = factored.beta != S(0) ? &C : nullptr;
  in.L0 = factored.gamma > S(0) ? &L0 : nullptr;
  in.may_have_zeros = layout.masked || (in.L0 != nullptr && (initial_plan->array() == S(0)).any());
  detail::PassOutputs<S> out;
  out.marginals = false;
  out.terms = false;
  Mat<S> plan;
  out.plan = &plan;
  parallel::Lease lease(ny * nx >= detail::kThreadedEntries ? std::clamp(threads, 1, 64) : 1);
  parallel::Workers& workers = lease.workers();
  std::vector<detail::PassScratch<S>> scratch(static_cast<size_t>(workers.threads()));
  if (!detail::plan_pass(in, factored, out, workers, scratch)) return {};
  return plan;
}

template Mat<float> plan_from_factors<float>(const FactoredPlan<float>&, const Mat<float>&,
                                             const Mat<float>&, const Vec<float>&,
                                             const Mat<float>*, const PlanMask*,
                                             std::span<const FixedRow>, int);
template Mat<double> plan_from_factors<double>(const FactoredPlan<double>&, const Mat<double>&,
                                               const Mat<double>&, const Vec<double>&,
                                               const Mat<double>*, const PlanMask*,
                                               std::span<const FixedRow>, int);

}  // namespace mamm::ot
