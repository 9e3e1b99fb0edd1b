// The solver's exp (src/ot/shifted_exp.hpp): Eigen's generic vectorised expf (pexp_float, what
// its SSE and AVX packets use) to the last bit on [-87, 0], within 2 ulp of the correctly rounded
// exp, exact zeros for -infinity, and the same value whether an entry falls in a full packet or the
// padded rest of a block.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "ot/shifted_exp.hpp"

#if defined(__GNUC__)
// Eigen's packet types carry vector attributes (as in shifted_exp.hpp).
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif

namespace mamm::ot {
namespace {

/// Eigen's generic vectorised expf (pexp_float) of x[0 .. n), n a multiple of the packet size.
/// Eigen's exp of an array calls it with SSE and AVX; its AVX-512 packets have an expf of their
/// own (a one-part ln 2 reduction), so the reference is called by name.
Eigen::ArrayXf eigen_generic_exp(const std::vector<float>& x) {
  namespace ei = Eigen::internal;
  using Packet = ei::packet_traits<float>::type;
  constexpr int w = ei::unpacket_traits<Packet>::size;
  Eigen::ArrayXf out(static_cast<Eigen::Index>(x.size()));
  for (size_t i = 0; i + w <= x.size(); i += w)
    ei::pstoreu(out.data() + i, ei::pexp_float(ei::ploadu<Packet>(x.data() + i)));
  return out;
}

TEST(ShiftedExp, MatchesEigenBitForBitAndExpWithin2Ulp) {
  // 200000 arguments from -87.33 to 0 (z - shift with shift 0), then the same shifted by 5. A
  // multiple of the packet size (4, 8 or 16 floats).
  const int n = 200000;
  std::vector<float> x(n), z(n), shift(n, 0.0f), acc(n, 0.0f);
  for (int i = 0; i < n; ++i)
    x[static_cast<size_t>(i)] = -87.33f * static_cast<float>(i) / static_cast<float>(n - 1);
  z = x;
  detail::shifted_exp(z.data(), shift.data(), acc.data(), n, false);
  const Eigen::ArrayXf eigen = eigen_generic_exp(x);
  int differ = 0;
  double worst_ulp = 0;
  for (int i = 0; i < n; ++i) {
    const size_t u = static_cast<size_t>(i);
    if (x[u] < -87.0f) continue;  // results near FLT_MIN lose precision (denormals)
    if (z[u] != eigen[i]) ++differ;
    const double want = std::exp(static_cast<double>(x[u]));
    const double ulp =
        std::abs(static_cast<double>(z[u]) - want) / (want * std::numeric_limits<float>::epsilon());
    worst_ulp = std::max(worst_ulp, ulp);
  }
  for (int i = 0; i < n; ++i) EXPECT_EQ(acc[static_cast<size_t>(i)], z[static_cast<size_t>(i)]);
  EXPECT_EQ(differ, 0);
  EXPECT_LT(worst_ulp, 2.0);
  // z - shift with a shift: the same values as Eigen's exp of the differences.
  std::vector<float> z2(n), shift2(n, 5.0f), acc2(n, 0.0f), arg(n);
  for (int i = 0; i < n; ++i) {
    const size_t u = static_cast<size_t>(i);
    z2[u] = x[u] + 5.0f;
    arg[u] = z2[u] - 5.0f;
  }
  detail::shifted_exp(z2.data(), shift2.data(), acc2.data(), n, false);
  const Eigen::ArrayXf eigen2 = eigen_generic_exp(arg);
  int differ2 = 0;
  for (int i = 0; i < n; ++i) {
    if (arg[static_cast<size_t>(i)] >= -87.0f)
      differ2 += z2[static_cast<size_t>(i)] != eigen2[i] ? 1 : 0;
  }
  EXPECT_EQ(differ2, 0);
}

TEST(ShiftedExp, NegativeInfinityIsExactlyZeroAndTheTailIsTheSameCode) {
  // One full packet (4, 8 or 16 floats with SSE, AVX or AVX-512) and a padded rest one shorter
  // holding the packet's first entries again: a -infinity in each part, an argument below the
  // clamp, a zero.
  constexpr int w =
      Eigen::internal::unpacket_traits<Eigen::internal::packet_traits<float>::type>::size;
  static_assert(w >= 4);
  const float inf = std::numeric_limits<float>::infinity();
  const float base[8] = {-1.0f, -inf, -100.0f, 0.0f, -3.0f, -10.0f, -0.5f, -2.0f};
  std::vector<float> z;
  for (int i = 0; i < w; ++i) z.push_back(base[i % 8]);
  for (int i = 0; i + 1 < w; ++i) z.push_back(z[static_cast<size_t>(i)]);
  const std::vector<float> x = z;
  std::vector<float> shift(z.size(), 0.0f), acc(z.size(), 1.0f), xe(z.size(), 0.0f);
  detail::shifted_exp(z.data(), shift.data(), acc.data(), static_cast<Eigen::Index>(z.size()), true,
                      xe.data());
  EXPECT_EQ(z[1], 0.0f);
  EXPECT_EQ(z[w + 1], 0.0f);
  EXPECT_EQ(xe[1], 0.0f);
  // Entry i of the full packet and entry w + i of the rest have the same argument.
  for (int i = 0; i + 1 < w; ++i)
    EXPECT_EQ(z[static_cast<size_t>(i)], z[static_cast<size_t>(w + i)]) << i;
  EXPECT_EQ(z[3], 1.0f);
  // Below -87.33 the result is exp(-87.33), about FLT_MIN: positive, tiny.
  EXPECT_GT(z[2], 0.0f);
  EXPECT_LT(z[2], 1.3e-38f);
  for (size_t i = 0; i < z.size(); ++i) {
    EXPECT_EQ(acc[i], 1.0f + z[i]) << i;
    if (x[i] > -87.0f) {
      EXPECT_FLOAT_EQ(xe[i], z[i] * x[i]) << i;
    }
  }
}

}  // namespace
}  // namespace mamm::ot
