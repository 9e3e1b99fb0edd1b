// The GW gradient and value against brute force, and the full objective's gradient against
// central finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <mamm/ot/fsugw_objective.hpp>
#include <mamm/ot/gw_gradient.hpp>
#include <mamm/ot/gw_loss.hpp>

#include "ot_test_util.hpp"

namespace mamm::ot {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// sum_{i,j,k,l} (D_Y[i,j] - D_X[k,l])^2 T[i,k] T[j,l], four loops.
double brute_gw(const MatrixXd& DY, const MatrixXd& DX, const MatrixXd& T) {
  double sum = 0;
  for (Index i = 0; i < DY.rows(); ++i)
    for (Index j = 0; j < DY.rows(); ++j)
      for (Index k = 0; k < DX.rows(); ++k)
        for (Index l = 0; l < DX.rows(); ++l) {
          const double d = DY(i, j) - DX(k, l);
          sum += d * d * T(i, k) * T(j, l);
        }
  return sum;
}

TEST(GwLoss, MatchesFourLoopSum) {
  const MatrixXd DY = test::random_distances(5, 2, 1), DX = test::random_distances(7, 3, 2);
  const MatrixXd T = test::random_matrix(5, 7, 3) / 35.0;
  EXPECT_NEAR(gw_loss<double>(DY, DX, T), brute_gw(DY, DX, T), 1e-14);
  EXPECT_NEAR(gw_loss<float>(DY.cast<float>(), DX.cast<float>(), T.cast<float>()),
              brute_gw(DY, DX, T), 1e-6);
}

TEST(GwGradient, MatchesFourLoopDerivative) {
  const MatrixXd DY = test::random_distances(4, 2, 4), DX = test::random_distances(6, 2, 5);
  const MatrixXd T = test::random_matrix(4, 6, 6);
  const MatrixXd G = gw_gradient<double>(DY, DX, T);
  for (Index i = 0; i < 4; ++i)
    for (Index k = 0; k < 6; ++k) {
      double g = 0;  // d/dT_ik of the quadratic form, symmetric D
      for (Index j = 0; j < 4; ++j)
        for (Index l = 0; l < 6; ++l) {
          const double d = DY(i, j) - DX(k, l);
          g += 2.0 * d * d * T(j, l);
        }
      EXPECT_NEAR(G(i, k), g, 1e-12) << i << "," << k;
    }
}

TEST(GwGradient, TargetMarginalFormMatchesPotWhenBalanced) {
  // With nu = b given explicitly, the gradient is POT's gwggrad: 2 (constC - D_Y T 2 D_X).
  const MatrixXd DY = test::random_distances(5, 2, 7), DX = test::random_distances(4, 2, 8);
  const MatrixXd T = test::random_matrix(5, 4, 9);
  const VectorXd mu = VectorXd::Constant(5, 0.2), nu = VectorXd::Constant(4, 0.25);
  const MatrixXd G = gw_gradient<double>(DY, DX, T, mu, nu);
  MatrixXd constC = (DY.cwiseAbs2() * mu) * Eigen::RowVectorXd::Ones(4) +
                    VectorXd::Ones(5) * (DX.cwiseAbs2() * nu).transpose();
  const MatrixXd expected = 2.0 * (constC - DY * T * (2.0 * DX));
  EXPECT_LT((G - expected).cwiseAbs().maxCoeff(), 1e-13);
}

struct FdCase {
  double alpha, lambda, epsilon;
  bool scale_by_rows, masked, with_c;
};

class ObjectiveGradient : public ::testing::TestWithParam<FdCase> {};

TEST_P(ObjectiveGradient, MatchesCentralDifferences) {
  const FdCase c = GetParam();
  for (unsigned seed = 0; seed < 3; ++seed) {
    const int ny = 5 + static_cast<int>(seed), nx = 7 - static_cast<int>(seed);
    const MatrixXd DY = test::random_distances(ny, 3, 10 + seed);
    const MatrixXd DX = test::random_distances(nx, 2, 20 + seed);
    const MatrixXd C = c.with_c ? test::random_matrix(ny, nx, 30 + seed) : MatrixXd();
    VectorXd b = test::random_matrix(nx, 1, 40 + seed, 0.5, 1.5).col(0);
    b /= b.sum();
    MatrixXd T = test::random_matrix(ny, nx, 50 + seed, 0.2, 1.0) / (ny * nx);
    Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> free_entry =
        Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(ny, nx, true);
    if (c.masked) {  // a block structure plus a dead column, as the keyframe constraints make
      for (int i = 0; i < ny; ++i)
        for (int k = 0; k < nx; ++k) {
          const bool example_row = i == ny - 1, example_col = k == nx - 1;
          free_entry(i, k) = (example_row == example_col) && k != 1;
        }
      T = free_entry.select(T, 0.0);
    }
    FsugwOptions options;
    options.alpha = c.alpha;
    options.lambda = c.lambda;
    options.epsilon = c.epsilon;
    options.scale_by_rows = c.scale_by_rows;
    MatrixXd grad;
    const FsugwTerms terms = fsugw_objective<double>(DY, DX, C, b, T, options, &grad);
    ASSERT_TRUE(std::isfinite(terms.objective));
    double num2 = 0, den2 = 0;
    for (int i = 0; i < ny; ++i)
      for (int k = 0; k < nx; ++k) {
        if (!free_entry(i, k)) continue;
        const double h = 1e-6 * T(i, k);
        MatrixXd Tp = T, Tm = T;
        Tp(i, k) += h;
        Tm(i, k) -= h;
        const double fd = (fsugw_objective<double>(DY, DX, C, b, Tp, options).objective -
                           fsugw_objective<double>(DY, DX, C, b, Tm, options).objective) /
                          (2 * h);
        num2 += (fd - grad(i, k)) * (fd - grad(i, k));
        den2 += grad(i, k) * grad(i, k);
      }
    const double rel = std::sqrt(num2 / den2);
    EXPECT_LT(rel, 1e-4) << "seed " << seed;
    EXPECT_LT(rel, 1e-6) << "seed " << seed << " (typical is ~1e-9)";
  }
}

constexpr double kInf = std::numeric_limits<double>::infinity();
INSTANTIATE_TEST_SUITE_P(Cases, ObjectiveGradient,
                         ::testing::Values(FdCase{0.8, 0.05, 1.0, true, false, true},
                                           FdCase{0.8, 0.05, 1.0, true, true, true},
                                           FdCase{0.3, 2.0, 0.01, false, false, true},
                                           FdCase{0.3, 2.0, 0.01, false, true, true},
                                           FdCase{1.0, 0.05, 0.1, true, false, false},
                                           FdCase{1.0, 0.05, 0.1, true, true, false},
                                           FdCase{0.5, kInf, 0.05, true, false, true},
                                           FdCase{0.5, kInf, 0.05, true, true, true}));

}  // namespace
}  // namespace mamm::ot
