// The balanced, GW-only limit of FSUGW against POT 0.8.2's entropic_gromov_wasserstein
// (fixtures by tools/make_pot_fixtures.py).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <mamm/ot/solve_fsugw.hpp>
#include <string>

#include "ot_test_util.hpp"

namespace mamm::ot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct PotCase {
  const char* name;
  bool scale_by_rows;  // false: epsilon as POT's; true: epsilon = POT's * #patches_y (same eps_eff)
  GradientMarginal marginal;
};

class PotFixture : public ::testing::TestWithParam<PotCase> {};

TEST_P(PotFixture, PlanAndGwMatchPot) {
  const PotCase c = GetParam();
  const auto f = test::read_fixture(std::string(MAMM_OT_FIXTURES) + "/pot_egw_" + c.name + ".txt");
  const MatrixXd& DY = f.at("D_Y");
  const MatrixXd& DX = f.at("D_X");
  const VectorXd p = f.at("p").col(0), q = f.at("q").col(0);
  const MatrixXd& expected = f.at("plan");
  const double pot_gw = f.at("gw")(0, 0);
  FsugwOptions options;
  options.alpha = 1.0;
  options.lambda = std::numeric_limits<double>::infinity();
  options.step_rule = StepRule::InverseEpsilon;
  options.scale_by_rows = c.scale_by_rows;
  options.gradient_marginal = c.marginal;
  options.epsilon = f.at("params")(0, 0) * (c.scale_by_rows ? static_cast<double>(DY.rows()) : 1);
  options.iterations = static_cast<int>(f.at("params")(0, 1));
  options.sinkhorn_tolerance = 1e-12;
  options.sinkhorn_iterations = 100000;
  const FsugwResult<double> r = solve_fsugw<double>(DY, DX, MatrixXd(), p, q, options);
  ASSERT_EQ(r.status, FsugwStatus::Success) << r.message;
  ASSERT_EQ(r.plan.rows(), expected.rows());
  ASSERT_EQ(r.plan.cols(), expected.cols());
  const double plan_rel =
      (r.plan - expected).cwiseAbs().maxCoeff() / expected.cwiseAbs().maxCoeff();
  const double gw_rel = std::abs(r.final.gw - pot_gw) / std::abs(pot_gw);
  RecordProperty("plan_rel_error", std::to_string(plan_rel));
  RecordProperty("gw_rel_error", std::to_string(gw_rel));
  EXPECT_LT(plan_rel, 1e-6) << c.name;
  EXPECT_LT(gw_rel, 1e-6) << c.name;
  std::printf("[ POT      ] %-14s scale_by_rows=%d marginal=%s: plan max rel %.2e, gw rel %.2e\n",
              c.name, c.scale_by_rows, to_string(c.marginal), plan_rel, gw_rel);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, PotFixture,
                         ::testing::Values(PotCase{"random_8x10", false, GradientMarginal::Target},
                                           PotCase{"random_8x10", false, GradientMarginal::Current},
                                           PotCase{"random_8x10", true, GradientMarginal::Current},
                                           PotCase{"sine_12x15", false, GradientMarginal::Target},
                                           PotCase{"sine_12x15", true, GradientMarginal::Current},
                                           PotCase{"random_30x25", false, GradientMarginal::Target},
                                           PotCase{"random_30x25", true,
                                                   GradientMarginal::Current}),
                         [](const ::testing::TestParamInfo<PotCase>& param_info) {
                           return std::string(param_info.param.name) +
                                  (param_info.param.scale_by_rows ? "_scaled" : "_unscaled") + "_" +
                                  to_string(param_info.param.marginal);
                         });

}  // namespace
}  // namespace mamm::ot
