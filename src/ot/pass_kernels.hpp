// Internal to ot/: the products of the factored pass (solve_factored.cpp) for one full block of
// N plan rows, written as register-tiled loops on Eigen's packets (AVX-512 or AVX2 + FMA
// on the presets' builds, SSE or scalar elsewhere: the same code): z = A W_X with the pass's other
// terms (form_z), and e U_X, e W_X^T and the block's small ones, U_Y[rows] B and W_Y[:, rows] (T
// U_X)[rows] (product).
//
// Why not Eigen's GEMM: the products are r_X = 16 deep (z = A W_X) or 16 wide (e U_X), shapes
// where Eigen's general kernel spends a good part of its time packing both operands, zeroing
// the destination and reloading its 24 x 4 tiles of it every 16 multiply-adds. The forms here
// read the operands where they lie (the block's z and e column-major N x L_X, A's block N x r,
// W_X r x L_X: column k of W_X is r contiguous numbers) and add the pass's other terms of z
// (g, beta C, gamma log T0, the mask) and its row maximum as each tile leaves the registers, so z
// is written once and not read back before the exp. Measured in docs/speed.md (step 31).
//
// Summation order: every entry of a product is sum_j in j order (one multiply-add chain per
// entry), whatever N, the thread or the tile: the pass is the same to the bit for any thread
// count (the blocks are fixed). Not the same rounding as Eigen's GEMM (which splits the sums into
// panels); tests/ot/test_pass_kernels.cpp checks the chains bit for bit, and the solver's tests
// check the plan against the stored-log-T path and POT.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>

namespace mamm::ot::detail {

#if defined(__GNUC__)
#pragma GCC diagnostic push
// Eigen's packet types carry vector attributes.
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif

namespace pass_kernels_impl {
namespace ei = Eigen::internal;
template <typename S>
using Packet = typename ei::packet_traits<S>::type;
template <typename S>
constexpr int kWidth = ei::unpacket_traits<Packet<S>>::size;
}  // namespace pass_kernels_impl

/// What z adds to A W_X, read at column k (all optional): z(i, k) = (A W_X)(i, k) + g[k]
/// + beta C(i, k) + gamma L0(i, k), and -infinity where allow(i, k) == 0. C, L0 and allow are
/// column-major with leading dimension `ld` (the plan's rows), already offset to the block's
/// first row.
template <typename S>
struct ZTerms {
  const S* g = nullptr;  // L_X
  const S* C = nullptr;
  S beta = 0;
  const S* L0 = nullptr;
  S gamma = 0;
  const std::uint8_t* allow = nullptr;
  Eigen::Index ld = 0;
};

/// z (N x nx, column-major, leading dimension N) = ab W_X + the terms, and mx (N) = its row
/// maxima (-infinity for a row with no allowed entry). ab: N x r column-major (leading dimension
/// N); wx: r x nx column-major (leading dimension r). Tiles of 2 packets of rows by 4 columns (8
/// accumulators: the FMA units' latency times their count on AVX2).
template <int N, typename S>
void form_z(const S* ab, const S* wx, Eigen::Index r, Eigen::Index nx, const ZTerms<S>& t, S* z,
            S* mx) {
  namespace ei = pass_kernels_impl::ei;
  using P = pass_kernels_impl::Packet<S>;
  constexpr int W = pass_kernels_impl::kWidth<S>;
  static_assert(N % (2 * W) == 0, "a block is whole row pairs of packets");
  using Eigen::Index;
  const S neg_inf = -std::numeric_limits<S>::infinity();
  const P pbeta = ei::pset1<P>(t.beta), pgamma = ei::pset1<P>(t.gamma);
  // The terms of one column's two packets, the mask, the store and the running maximum.
  auto finish = [&](P c0, P c1, Index k, Index i0, P& m0, P& m1) {
    const P gk = ei::pset1<P>(t.g[k]);
    c0 = ei::padd(c0, gk);
    c1 = ei::padd(c1, gk);
    const Index off = k * t.ld + i0;
    if (t.C != nullptr) {
      c0 = ei::pmadd(pbeta, ei::ploadu<P>(t.C + off), c0);
      c1 = ei::pmadd(pbeta, ei::ploadu<P>(t.C + off + W), c1);
    }
    if (t.L0 != nullptr) {
      c0 = ei::pmadd(pgamma, ei::ploadu<P>(t.L0 + off), c0);
      c1 = ei::pmadd(pgamma, ei::ploadu<P>(t.L0 + off + W), c1);
    }
    S* zo = z + k * N + i0;
    ei::pstoreu(zo, c0);
    ei::pstoreu(zo + W, c1);
    if (t.allow != nullptr) {  // a plain loop (vectorised by the compiler)
      const std::uint8_t* ap = t.allow + off;
      for (int j = 0; j < 2 * W; ++j) zo[j] = ap[j] != 0 ? zo[j] : neg_inf;
      c0 = ei::ploadu<P>(zo);
      c1 = ei::ploadu<P>(zo + W);
    }
    m0 = ei::pmax(m0, c0);
    m1 = ei::pmax(m1, c1);
  };
  for (Index i0 = 0; i0 < N; i0 += 2 * W) {
    P m0 = ei::pset1<P>(neg_inf), m1 = m0;
    const S* a = ab + i0;
    Index k = 0;
    for (; k + 4 <= nx; k += 4) {
      P c00 = ei::pset1<P>(S(0)), c01 = c00, c10 = c00, c11 = c00, c20 = c00, c21 = c00, c30 = c00,
        c31 = c00;
      const S* w = wx + k * r;
      for (Index j = 0; j < r; ++j) {
        const P a0 = ei::ploadu<P>(a + j * N), a1 = ei::ploadu<P>(a + j * N + W);
        const P w0 = ei::pset1<P>(w[j]), w1 = ei::pset1<P>(w[r + j]),
                w2 = ei::pset1<P>(w[2 * r + j]), w3 = ei::pset1<P>(w[3 * r + j]);
        c00 = ei::pmadd(a0, w0, c00);
        c01 = ei::pmadd(a1, w0, c01);
        c10 = ei::pmadd(a0, w1, c10);
        c11 = ei::pmadd(a1, w1, c11);
        c20 = ei::pmadd(a0, w2, c20);
        c21 = ei::pmadd(a1, w2, c21);
        c30 = ei::pmadd(a0, w3, c30);
        c31 = ei::pmadd(a1, w3, c31);
      }
      finish(c00, c01, k, i0, m0, m1);
      finish(c10, c11, k + 1, i0, m0, m1);
      finish(c20, c21, k + 2, i0, m0, m1);
      finish(c30, c31, k + 3, i0, m0, m1);
    }
    for (; k < nx; ++k) {
      P c0 = ei::pset1<P>(S(0)), c1 = c0;
      const S* w = wx + k * r;
      for (Index j = 0; j < r; ++j) {
        const P wj = ei::pset1<P>(w[j]);
        c0 = ei::pmadd(ei::ploadu<P>(a + j * N), wj, c0);
        c1 = ei::pmadd(ei::ploadu<P>(a + j * N + W), wj, c1);
      }
      finish(c0, c1, k, i0, m0, m1);
    }
    ei::pstoreu(mx + i0, m0);
    ei::pstoreu(mx + i0 + W, m1);
  }
}

/// out (rows x r, column-major, leading dimension rows) = e u, e: rows x nx column-major with
/// leading dimension lde, u: nx x r with u(k, j) = u[k * uk + j * uj]. rows is a multiple of 2
/// packets. Tiles of 2 packets of rows by 4 columns of u, the columns of e in chunks that stay in
/// the first-level cache; each entry one multiply-add chain over k in order.
template <typename S>
void product(Eigen::Index rows, const S* e, Eigen::Index lde, const S* u, Eigen::Index uk,
             Eigen::Index uj, Eigen::Index r, Eigen::Index nx, S* out) {
  namespace ei = pass_kernels_impl::ei;
  using P = pass_kernels_impl::Packet<S>;
  constexpr int W = pass_kernels_impl::kWidth<S>;
  using Eigen::Index;
  // 2W rows x 256 columns of e: 16 KiB of floats, half the first-level cache.
  constexpr Index kChunk = 256;
  const Index R = rows;
  for (Index j = 0; j < R * r; ++j) out[j] = S(0);
  for (Index k0 = 0; k0 < nx; k0 += kChunk) {
    const Index k1 = std::min(nx, k0 + kChunk);
    for (Index i0 = 0; i0 < R; i0 += 2 * W) {
      Index j0 = 0;
      for (; j0 + 4 <= r; j0 += 4) {
        S* o = out + j0 * R + i0;
        P c00 = ei::ploadu<P>(o), c01 = ei::ploadu<P>(o + W), c10 = ei::ploadu<P>(o + R),
          c11 = ei::ploadu<P>(o + R + W), c20 = ei::ploadu<P>(o + 2 * R),
          c21 = ei::ploadu<P>(o + 2 * R + W), c30 = ei::ploadu<P>(o + 3 * R),
          c31 = ei::ploadu<P>(o + 3 * R + W);
        for (Index k = k0; k < k1; ++k) {
          const S* ek = e + k * lde + i0;
          const S* ukp = u + k * uk + j0 * uj;
          const P e0 = ei::ploadu<P>(ek), e1 = ei::ploadu<P>(ek + W);
          const P u0 = ei::pset1<P>(ukp[0]), u1 = ei::pset1<P>(ukp[uj]),
                  u2 = ei::pset1<P>(ukp[2 * uj]), u3 = ei::pset1<P>(ukp[3 * uj]);
          c00 = ei::pmadd(e0, u0, c00);
          c01 = ei::pmadd(e1, u0, c01);
          c10 = ei::pmadd(e0, u1, c10);
          c11 = ei::pmadd(e1, u1, c11);
          c20 = ei::pmadd(e0, u2, c20);
          c21 = ei::pmadd(e1, u2, c21);
          c30 = ei::pmadd(e0, u3, c30);
          c31 = ei::pmadd(e1, u3, c31);
        }
        ei::pstoreu(o, c00);
        ei::pstoreu(o + W, c01);
        ei::pstoreu(o + R, c10);
        ei::pstoreu(o + R + W, c11);
        ei::pstoreu(o + 2 * R, c20);
        ei::pstoreu(o + 2 * R + W, c21);
        ei::pstoreu(o + 3 * R, c30);
        ei::pstoreu(o + 3 * R + W, c31);
      }
      for (; j0 < r; ++j0) {
        S* o = out + j0 * R + i0;
        P c0 = ei::ploadu<P>(o), c1 = ei::ploadu<P>(o + W);
        for (Index k = k0; k < k1; ++k) {
          const P ukj = ei::pset1<P>(u[k * uk + j0 * uj]);
          c0 = ei::pmadd(ei::ploadu<P>(e + k * lde + i0), ukj, c0);
          c1 = ei::pmadd(ei::ploadu<P>(e + k * lde + i0 + W), ukj, c1);
        }
        ei::pstoreu(o, c0);
        ei::pstoreu(o + W, c1);
      }
    }
  }
}

/// True when `rows` suits product() and form_z (whole pairs of packets).
template <typename S>
constexpr bool whole_packet_pairs(Eigen::Index rows) {
  return rows % (2 * pass_kernels_impl::kWidth<S>) == 0;
}

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

}  // namespace mamm::ot::detail
