// Golden plans: three small problems whose plans are pinned to the last bits, so a silent
// numerical change (a reordered sum, a different exp, a changed default) fails CI. If a change
// is intended, regenerate the numbers (print the plan with %.17g) and say why in the commit.
#include <gtest/gtest.h>

#include <limits>
#include <mamm/ot/solve_fsugw.hpp>
#include <vector>

#include "ot_test_util.hpp"

namespace mamm::ot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Relative to the plan's max entry; the numbers were produced by this library (g++ 12, -O3,
// x86-64 SSE2 Eigen 3.4). Tight enough to catch any algorithmic change, loose enough for a
// different compiler's rounding.
constexpr double kTolerance = 1e-12;

void expect_plan(const FsugwResult<double>& r, int rows, int cols,
                 const std::vector<double>& golden) {
  ASSERT_TRUE(r.ok()) << r.brief_report();
  ASSERT_EQ(r.plan.rows(), rows);
  ASSERT_EQ(r.plan.cols(), cols);
  const double scale = r.plan.maxCoeff();
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < cols; ++k) {
      EXPECT_NEAR(r.plan(i, k), golden[static_cast<size_t>(i * cols + k)], kTolerance * scale)
          << "entry " << i << "," << k;
    }
  }
}

TEST(GoldenPlan, DefaultOptions3x4) {
  // fsugw 3x4: success, 25 iterations, objective -2.422916e+00 -> -2.566512e+00 (gw 1.3397e-01,
  // w 3.9455e-01, kl 4.5646e-03, entropy 3.1254e+00), step 0.8696
  const MatrixXd DY = test::random_distances(3, 2, 101), DX = test::random_distances(4, 2, 102);
  const MatrixXd C = test::random_matrix(3, 4, 103);
  const VectorXd a = VectorXd::Constant(3, 1.0 / 3), b = VectorXd::Constant(4, 0.25);
  expect_plan(solve_fsugw<double>(DY, DX, C, a, b), 3, 4,
              {
                  0.26605172221601264,
                  0.022269897508862196,
                  0.023785387862304372,
                  0.021226325746154077,
                  0.006294240823985578,
                  0.10891224288736005,
                  0.08918789914193007,
                  0.1289389504800576,
                  0.009916096953390238,
                  0.12228241949686672,
                  0.1022372548155097,
                  0.09889756206756663,
              });
}

TEST(GoldenPlan, BalancedMasked4x3) {
  // fsugw 4x3: success, 25 iterations, objective 1.414923e-01 -> -4.356986e-02 (gw 2.1084e-01,
  // w 4.9133e-01, kl 0.0000e+00, entropy 2.8958e+00), step 1.777
  const MatrixXd DY = test::random_distances(4, 3, 104), DX = test::random_distances(3, 3, 105);
  const MatrixXd C = test::random_matrix(4, 3, 106);
  const VectorXd a = VectorXd::Constant(4, 0.25);
  VectorXd b(3);
  b << 0.3, 0.3, 0.4;
  FsugwOptions o;
  o.lambda = std::numeric_limits<double>::infinity();
  o.alpha = 0.5;
  o.epsilon = 0.5;
  PlanMask m = PlanMask::Ones(4, 3);
  m(0, 2) = 0;
  m(3, 0) = 0;
  expect_plan(solve_fsugw<double>(DY, DX, C, a, b, o, nullptr, &m), 4, 3,
              {
                  0.21658099800916022,
                  0.03341900199083978,
                  0.0,
                  0.030933046440324057,
                  0.0011047473447039632,
                  0.21796220621497195,
                  0.052485955137068316,
                  0.19068627032797236,
                  0.006827774534959328,
                  0.0,
                  0.07478998018779462,
                  0.1752100198122054,
              });
}

TEST(GoldenPlan, GwOnlyFixedRowInverseEpsilon3x5) {
  // fsugw 3x5: success, 10 iterations, objective 1.494360e-01 -> -3.699179e-01 (gw 2.6943e-02, w
  // 0.0000e+00, kl 3.8092e-01, entropy 2.3680e+00), step 5
  const MatrixXd DY = test::random_distances(3, 2, 107), DX = test::random_distances(5, 2, 108);
  VectorXd a(3);
  a << 0.2, 0.5, 0.3;
  const VectorXd b = VectorXd::Constant(5, 0.2);
  FsugwOptions o;
  o.alpha = 1;
  o.lambda = 0.02;
  o.epsilon = 0.2;
  o.step_rule = StepRule::InverseEpsilon;
  o.iterations = 10;
  const std::vector<FixedRow> fixed = {{1, 3}};
  expect_plan(solve_fsugw<double>(DY, DX, MatrixXd(), a, b, o, nullptr, nullptr, fixed), 3, 5,
              {
                  0.15297058875834466,
                  0.008568071929836043,
                  1.5477289783344262e-08,
                  0.038461260545898,
                  6.328863152937124e-08,
                  0.0,
                  0.0,
                  0.0,
                  0.5,
                  0.0,
                  1.5811720687796565e-10,
                  0.00019561922471011386,
                  0.16920370954039654,
                  2.831156218901701e-11,
                  0.1306006710484646,
              });
}

}  // namespace
}  // namespace mamm::ot
