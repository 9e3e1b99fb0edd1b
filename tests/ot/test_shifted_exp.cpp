// The solver's exp (src/ot/shifted_exp.hpp): Eigen's expf to the last bit on [-87, 0], within
// 2 ulp of the correctly rounded exp, exact zeros for -infinity, and the same value whether an
// entry falls in a full packet or the padded rest of a block.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "ot/shifted_exp.hpp"

namespace mamm::ot {
namespace {

TEST(ShiftedExp, MatchesEigenBitForBitAndExpWithin2Ulp) {
  // 200000 arguments from -87.33 to 0 (z - shift with shift 0), then the same shifted by 5. A
  // multiple of the packet size, so that Eigen's exp of the array takes its packet path for all.
  const int n = 200000;
  std::vector<float> x(n), z(n), shift(n, 0.0f), acc(n, 0.0f);
  for (int i = 0; i < n; ++i)
    x[static_cast<size_t>(i)] = -87.33f * static_cast<float>(i) / static_cast<float>(n - 1);
  z = x;
  detail::shifted_exp(z.data(), shift.data(), acc.data(), n, false);
  const Eigen::ArrayXf eigen = Eigen::Map<const Eigen::ArrayXf>(x.data(), n).exp();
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
  const Eigen::ArrayXf eigen2 = Eigen::Map<const Eigen::ArrayXf>(arg.data(), n).exp();
  int differ2 = 0;
  for (int i = 0; i < n; ++i) {
    if (arg[static_cast<size_t>(i)] >= -87.0f)
      differ2 += z2[static_cast<size_t>(i)] != eigen2[i] ? 1 : 0;
  }
  EXPECT_EQ(differ2, 0);
}

TEST(ShiftedExp, NegativeInfinityIsExactlyZeroAndTheTailIsTheSameCode) {
  // 13 entries (one packet of 8 and a padded rest of 5 with AVX; three of 4 and a rest of 1 with
  // SSE), a -infinity in each part, an argument below the clamp.
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> z = {-1.0f, -inf,  -0.5f, 0.0f,  -3.0f, -10.0f, -100.0f,
                          -2.0f, -1.0f, -inf,  -0.5f, 0.0f,  -3.0f};
  const std::vector<float> x = z;
  std::vector<float> shift(z.size(), 0.0f), acc(z.size(), 1.0f), xe(z.size(), 0.0f);
  detail::shifted_exp(z.data(), shift.data(), acc.data(), static_cast<Eigen::Index>(z.size()), true,
                      xe.data());
  EXPECT_EQ(z[1], 0.0f);
  EXPECT_EQ(z[9], 0.0f);
  EXPECT_EQ(xe[1], 0.0f);
  // Entries 0 and 8, 2 and 10, 3 and 11, 4 and 12 have the same argument, one in a full packet
  // and one in the rest.
  EXPECT_EQ(z[0], z[8]);
  EXPECT_EQ(z[2], z[10]);
  EXPECT_EQ(z[3], z[11]);
  EXPECT_EQ(z[4], z[12]);
  EXPECT_EQ(z[3], 1.0f);
  // Below -87.33 the result is exp(-87.33), about FLT_MIN: positive, tiny.
  EXPECT_GT(z[6], 0.0f);
  EXPECT_LT(z[6], 1.3e-38f);
  for (size_t i = 0; i < z.size(); ++i) {
    EXPECT_EQ(acc[i], 1.0f + z[i]) << i;
    if (x[i] > -87.0f) {
      EXPECT_FLOAT_EQ(xe[i], z[i] * x[i]) << i;
    }
  }
}

}  // namespace
}  // namespace mamm::ot
