// The factored pass's two products (src/ot/pass_kernels.hpp) against the plain sums they stand
// for: every entry one multiply-add chain in order, so with FMA the same bits as std::fma in a
// loop (what makes the plan independent of tiles and threads), and within rounding of double
// otherwise. Shapes with remainders: 13 columns (tiles of 4), ranks 5 and 10 (tiles of 4 of u).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

#include "ot/pass_kernels.hpp"

namespace mamm::ot::detail {
namespace {

using Eigen::Index;
constexpr int N = 64;

template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> random(Index rows, Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> m(rows, cols);
  for (Index k = 0; k < cols; ++k)
    for (Index i = 0; i < rows; ++i) m(i, k) = static_cast<S>(u(rng));
  return m;
}

// The chain the kernels promise, entry by entry.
template <typename S>
S chain_fma(S acc, S a, S b) {
#if defined(__FMA__)
  return std::fma(a, b, acc);
#else
  return acc + a * b;
#endif
}

template <typename S>
void check_form_z(Index r, Index nx, bool terms, bool masked, unsigned seed) {
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const Index ld = N + 7;  // the plan has more rows than the block; the block starts at row 3
  const Mat ab = random<S>(N, r, seed), wx = random<S>(r, nx, seed + 1);
  const Mat g = random<S>(nx, 1, seed + 2), C = random<S>(ld, nx, seed + 3),
            L0 = random<S>(ld, nx, seed + 4);
  std::vector<std::uint8_t> allow(static_cast<size_t>(ld * nx), 1);
  std::mt19937 rng(seed + 5);
  for (auto& v : allow) v = rng() % 5 != 0;
  for (Index k = 0; k < nx; ++k) allow[static_cast<size_t>(k * ld + 3 + 10)] = 0;  // row 10 off
  ZTerms<S> t;
  t.g = g.data();
  t.ld = ld;
  if (terms) {
    t.C = C.data() + 3;
    t.beta = S(-0.75);
    t.L0 = L0.data() + 3;
    t.gamma = S(0.3);
  }
  if (masked) t.allow = allow.data() + 3;
  Mat z(N, nx);
  std::vector<S> mx(N);
  form_z<N, S>(ab.data(), wx.data(), r, nx, t, z.data(), mx.data());
  const S neg_inf = -std::numeric_limits<S>::infinity();
  for (Index i = 0; i < N; ++i) {
    S row_max = neg_inf;
    for (Index k = 0; k < nx; ++k) {
      S c = 0;
      for (Index j = 0; j < r; ++j) c = chain_fma(c, ab(i, j), wx(j, k));
      c += g(k);
      if (terms) {
        c = chain_fma(c, t.beta, C(3 + i, k));
        c = chain_fma(c, t.gamma, L0(3 + i, k));
      }
      if (masked && allow[static_cast<size_t>(k * ld + 3 + i)] == 0) c = neg_inf;
      ASSERT_EQ(z(i, k), c) << i << "," << k;
      row_max = std::max(row_max, c);
    }
    ASSERT_EQ(mx[static_cast<size_t>(i)], row_max) << i;
  }
  if (masked) {
    EXPECT_EQ(mx[10], neg_inf);
  }
}

template <typename S>
void check_e_u(Index r, Index nx, unsigned seed) {
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const Mat e = random<S>(N, nx, seed), ut = random<S>(r, nx, seed + 1);  // u(k, j) = ut(j, k)
  Mat out(N, r);
  product<S>(N, e.data(), N, ut.data(), r, 1, r, nx, out.data());  // e U_X, U_X^T given
  const Eigen::MatrixXd ref = e.template cast<double>() * ut.template cast<double>().transpose();
  for (Index j = 0; j < r; ++j) {
    for (Index i = 0; i < N; ++i) {
      S c = 0;
      for (Index k = 0; k < nx; ++k) c = chain_fma(c, e(i, k), ut(j, k));
      ASSERT_EQ(out(i, j), c) << i << "," << j;
      // and the chain is the product (an independent sum in double)
      ASSERT_NEAR(static_cast<double>(out(i, j)), ref(i, j),
                  (std::is_same_v<S, float> ? 1e-4 : 1e-12) * (1.0 + std::abs(ref(i, j))));
    }
  }
}

// product() with the strides the pass gives it: a block of rows inside a taller matrix (U_Y's
// rows r0.. with leading dimension L_Y) times a column-major right factor (B, or T U_X).
template <typename S>
void check_product(Index rows, Index depth, Index r, unsigned seed) {
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const Index tall = rows + 9, r0 = 5;
  const Mat e = random<S>(tall, depth, seed), u = random<S>(depth, r, seed + 1);
  Mat out(rows, r);
  product<S>(rows, e.data() + r0, tall, u.data(), 1, depth, r, depth, out.data());
  for (Index j = 0; j < r; ++j) {
    for (Index i = 0; i < rows; ++i) {
      S c = 0;
      for (Index k = 0; k < depth; ++k) c = chain_fma(c, e(r0 + i, k), u(k, j));
      ASSERT_EQ(out(i, j), c) << i << "," << j;
    }
  }
}

TEST(PassKernels, FormZIsTheInOrderChainWithItsTermsMaskAndRowMax) {
  for (const bool terms : {false, true}) {
    for (const bool masked : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "terms " << terms << " masked " << masked);
      check_form_z<float>(16, 13, terms, masked, 1);
      check_form_z<float>(5, 4, terms, masked, 2);
      check_form_z<double>(10, 13, terms, masked, 3);
    }
  }
}

TEST(PassKernels, TimesUIsTheInOrderChainAcrossColumnChunks) {
  // 600 columns: three of product's 256-column chunks, the last partial.
  check_e_u<float>(16, 600, 4);
  check_e_u<float>(10, 13, 5);
  check_e_u<double>(5, 300, 6);
  check_product<float>(64, 32, 16, 7);  // U_Y[rows] B
  check_product<float>(32, 64, 16, 8);  // W_Y[:, rows] (T U_X)[rows]
  check_product<double>(16, 7, 3, 9);
}

}  // namespace
}  // namespace mamm::ot::detail
