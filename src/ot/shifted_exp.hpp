// Internal to ot/: e = exp(z - shift) over one column of a row block, with the row sums, in the
// solver's innermost loop (solve_factored.cpp).
//
// Single precision uses the range reduction and degree-6 polynomial of Eigen's generic
// vectorised expf, pexp_float (Cephes: x = m ln 2 + r, |r| <= ln 2 / 2; Eigen's SSE and AVX
// packets use it, its AVX-512 packets have an expf of their own with a one-part ln 2), but forms
// 2^m by writing m + 127 into the exponent bits. Eigen scales by 2^m in four multiplications so
// that any m is safe; here the argument is clamped to [-87.33, 0] first (z <= shift: the shift is
// the row max), so 2^m is a normal float and one multiplication is exact. Measured on the bench
// machine: 0.28 ns per entry against Eigen's 0.51 (exp and the row sum of a 32 x 584 block, one
// core, AVX2), and the same value as pexp_float to the last bit for arguments in [-87, 0]
// (tests/ot/test_shifted_exp.cpp; between -87.33 and -87 the results are near FLT_MIN and may
// round differently). Below -87.33 (e^-87.33 ~ 1.2e-38) the result is about 1.2e-38 instead of a
// smaller number: invisible next to the row's largest entry, 1. Double precision uses Eigen's exp.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>

namespace mamm::ot::detail {

#if defined(__GNUC__)
#pragma GCC diagnostic push
// Eigen's packet types carry vector attributes.
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif

namespace shifted_exp_impl {
namespace ei = Eigen::internal;
using Packet = ei::packet_traits<float>::type;
using PacketI = ei::unpacket_traits<Packet>::integer_packet;
constexpr int kWidth = ei::unpacket_traits<Packet>::size;

/// The smallest argument: e^-87.33 ~ 1.2e-38, FLT_MIN, and 2^m stays a normal float.
constexpr float kLowest = -87.33f;

/// exp(x) for x in [kLowest, 0] (see the top of this file).
inline Packet exp_nonpositive(Packet x) {
  // m = round(x / ln 2) through the 1.5 * 2^23 rounding constant, whose low bits then hold m.
  const Packet magic = ei::pset1<Packet>(12582912.0f);
  const Packet k = ei::pmadd(x, ei::pset1<Packet>(1.44269504088896341f), magic);
  const Packet m = ei::psub(k, magic);
  Packet r = ei::pmadd(m, ei::pset1<Packet>(-0.693359375f), x);  // x - m ln 2 in two parts
  r = ei::pmadd(m, ei::pset1<Packet>(2.12194440e-4f), r);
  const Packet r2 = ei::pmul(r, r), r3 = ei::pmul(r2, r);
  Packet y = ei::pmadd(ei::pset1<Packet>(1.9875691500e-4f), r, ei::pset1<Packet>(1.3981999507e-3f));
  Packet y1 =
      ei::pmadd(ei::pset1<Packet>(4.1665795894e-2f), r, ei::pset1<Packet>(1.6666665459e-1f));
  const Packet y2 = ei::padd(r, ei::pset1<Packet>(1.0f));
  y = ei::pmadd(y, r, ei::pset1<Packet>(8.3334519073e-3f));
  y1 = ei::pmadd(y1, r, ei::pset1<Packet>(5.0000001201e-1f));
  y = ei::pmadd(y, r3, y1);
  y = ei::pmadd(y, r2, y2);  // exp(r)
  // 2^m: the bits of k are 0x4B400000 + m; (m + 127) << 23 is 2^m (m in [-126, 0]).
  const PacketI bits = ei::psub(ei::preinterpret<PacketI>(k), ei::pset1<PacketI>(0x4B400000 - 127));
  return ei::pmul(y, ei::preinterpret<Packet>(ei::plogical_shift_left<23>(bits)));
}
}  // namespace shifted_exp_impl

/// z[j] <- exp(x_j) and acc[j] += z[j] for j < n, x_j = z[j] - shift[j] <= 0 (NaN excluded),
/// clamped from below at -87.33 in single precision; z[j] = -infinity gives exactly 0 when
/// `zero_neg_inf`. With `xe`, also xe[j] += exp(x_j) x_j (so that sum T log T needs no log:
/// log T = log(a_i / rowsum) + x). Every entry goes through the same packet code (the last few
/// padded), so a value depends on its argument only.
inline void shifted_exp(float* z, const float* shift, float* acc, Eigen::Index n, bool zero_neg_inf,
                        float* xe = nullptr) {
  namespace ei = Eigen::internal;
  using shifted_exp_impl::kWidth;
  using shifted_exp_impl::Packet;
  const Packet neg_inf = ei::pset1<Packet>(-std::numeric_limits<float>::infinity());
  const Packet lowest = ei::pset1<Packet>(shifted_exp_impl::kLowest);
  auto one = [&](const Packet zj, const Packet sj, float* zo, float* ao, float* xo) {
    const Packet x = ei::pmax(ei::psub(zj, sj), lowest);
    Packet e = shifted_exp_impl::exp_nonpositive(x);
    if (zero_neg_inf) e = ei::pandnot(e, ei::pcmp_eq(zj, neg_inf));
    ei::pstoreu(zo, e);
    ei::pstoreu(ao, ei::padd(ei::ploadu<Packet>(ao), e));
    if (xo != nullptr) ei::pstoreu(xo, ei::pmadd(e, x, ei::ploadu<Packet>(xo)));
  };
  Eigen::Index j = 0;
  for (; j + kWidth <= n; j += kWidth) {
    one(ei::ploadu<Packet>(z + j), ei::ploadu<Packet>(shift + j), z + j, acc + j,
        xe != nullptr ? xe + j : nullptr);
  }
  if (j < n) {  // the rest of a short block through the same packet code, padded with zeros
    alignas(64) float zt[kWidth] = {}, st[kWidth] = {}, at[kWidth] = {}, xt[kWidth] = {};
    const Eigen::Index rest = n - j;
    for (Eigen::Index i = 0; i < rest; ++i) zt[i] = z[j + i], st[i] = shift[j + i];
    one(ei::pload<Packet>(zt), ei::pload<Packet>(st), zt, at, xe != nullptr ? xt : nullptr);
    for (Eigen::Index i = 0; i < rest; ++i) {
      z[j + i] = zt[i];
      acc[j + i] += at[i];
      if (xe != nullptr) xe[j + i] += xt[i];
    }
  }
}

inline void shifted_exp(double* z, const double* shift, double* acc, Eigen::Index n,
                        bool zero_neg_inf, double* xe = nullptr) {
  using Col = Eigen::Array<double, Eigen::Dynamic, 1>;
  Eigen::Map<Col> zc(z, n), ac(acc, n);
  const Eigen::Map<const Col> sc(shift, n);
  const Col x = zc - sc;
  if (zero_neg_inf) {
    zc = (zc == -std::numeric_limits<double>::infinity()).select(0.0, x.exp());
    if (xe != nullptr) Eigen::Map<Col>(xe, n) += (zc > 0.0).select(zc * x, 0.0);
  } else {
    zc = x.exp();
    if (xe != nullptr) Eigen::Map<Col>(xe, n) += zc * x;
  }
  ac += zc;
}

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

}  // namespace mamm::ot::detail
