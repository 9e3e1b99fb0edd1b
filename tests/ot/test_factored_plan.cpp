// The low-rank solver's factored path (no stored log T) against the stored-log-T path with the
// same factors, and plan_from_factors against the cost-corrected plan computed independently.
#include <gtest/gtest.h>

#include <cmath>
#include <mamm/ot/factored_plan.hpp>
#include <mamm/ot/solve_fsugw.hpp>
#include <string>
#include <vector>

#include "ot_test_util.hpp"

namespace mamm::ot {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd uniform(Index n) { return VectorXd::Constant(n, 1.0 / static_cast<double>(n)); }

struct Problem {
  MatrixXd DY, DX, C;
  LowRankFactors<double> lr;
};

// Patch distances (p = 11) of two smooth signals, a W cost between them, rank-12 / rank-10 factors.
Problem make_problem(int frames_y, int frames_x, unsigned seed) {
  const MatrixXd y = test::smooth_signal(frames_y, seed),
                 x = test::smooth_signal(frames_x, seed + 100);
  const MatrixXd PY = test::patches(y, 11), PX = test::patches(x, 11);
  Problem p;
  p.DX = test::cdist(PX, PX);
  const double nx = p.DX.maxCoeff();
  p.DX /= nx;
  p.DY = test::cdist(PY, PY);
  p.DY /= p.DY.maxCoeff();
  p.C = test::cdist(PY, PX) / nx;
  low_rank_symmetric<double>(p.DY, 12, p.lr.U_Y, p.lr.W_Y);
  low_rank_symmetric<double>(p.DX, 10, p.lr.U_X, p.lr.W_X);
  return p;
}

struct Case {
  std::string name;
  FsugwOptions options;
  bool mask = false, warm = false, no_cost = false;
};

// The factored path's solve of a problem with its factors (no trace), default options otherwise.
FsugwResult<double> solve_factored_path(const Problem& p) {
  FsugwOptions o;
  o.record_trace = false;
  return solve_fsugw<double>(p.DY, p.DX, p.C, uniform(p.DY.rows()), uniform(p.DX.rows()), o,
                             nullptr, nullptr, {}, &p.lr);
}

std::vector<Case> cases() {
  std::vector<Case> out;
  out.push_back({"defaults", {}, false, false, false});
  out.push_back({"mask and a fixed row", {}, true, false, false});
  out.push_back({"warm start with zero entries", {}, false, true, false});
  FsugwOptions gw_only;
  gw_only.alpha = 1.0;
  out.push_back({"GW only, no cost", gw_only, false, false, true});
  FsugwOptions inverse;
  inverse.step_rule = StepRule::InverseEpsilon;  // s = 1 / eps: the history is dropped every step
  out.push_back({"step 1/eps, warm start", inverse, true, true, false});
  FsugwOptions target;
  target.gradient_marginal = GradientMarginal::Target;
  target.lambda = 0.5;
  out.push_back({"target marginal, lambda 0.5", target, false, false, false});
  return out;
}

TEST(FactoredPlan, SameArithmeticAsTheStoredLogTPath) {
  const Problem p = make_problem(90, 75, 5);  // 80 x 65 patches, partial 32-row blocks
  const Index ny = p.DY.rows(), nx = p.DX.rows();
  PlanMask mask = PlanMask::Ones(ny, nx);
  mask.block(10, 20, 15, 12).setZero();
  mask.col(3).setZero();
  const std::vector<FixedRow> fixed = {{7, 30}, {ny - 1, 2}};
  MatrixXd warm = test::random_matrix(static_cast<int>(ny), static_cast<int>(nx), 9, 0.1, 1.0);
  warm.block(40, 0, 5, 30).setZero();
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    FsugwOptions o = c.options;
    o.iterations = 12;
    o.record_trace = false;  // the factored path
    const MatrixXd C = c.no_cost ? MatrixXd() : p.C;
    const PlanMask* m = c.mask ? &mask : nullptr;
    const std::span<const FixedRow> f =
        c.mask ? std::span<const FixedRow>(fixed) : std::span<const FixedRow>();
    const MatrixXd* init = c.warm ? &warm : nullptr;
    const FsugwResult<double> factored =
        solve_fsugw<double>(p.DY, p.DX, C, uniform(ny), uniform(nx), o, init, m, f, &p.lr);
    o.record_trace = true;  // the trace keeps log T stored: the reference path
    const FsugwResult<double> stored =
        solve_fsugw<double>(p.DY, p.DX, C, uniform(ny), uniform(nx), o, init, m, f, &p.lr);
    ASSERT_TRUE(factored.ok()) << factored.brief_report();
    ASSERT_TRUE(stored.ok()) << stored.brief_report();
    EXPECT_FALSE(factored.factored.empty());
    EXPECT_TRUE(stored.factored.empty());
    EXPECT_EQ(factored.iterations, stored.iterations);
    // The step's range is summed in another order.
    EXPECT_NEAR(factored.step, stored.step, 1e-12 * stored.step);
    const double diff =
        (factored.plan - stored.plan).cwiseAbs().maxCoeff() / stored.plan.maxCoeff();
    EXPECT_LT(diff, 1e-9);
    for (const char* what : {"gw", "w", "kl", "entropy", "objective"}) {
      SCOPED_TRACE(what);
      const auto get = [&](const FsugwTerms& t) {
        const std::string w = what;
        return w == "gw"        ? t.gw
               : w == "w"       ? t.w
               : w == "kl"      ? t.kl
               : w == "entropy" ? t.entropy
                                : t.objective;
      };
      EXPECT_NEAR(get(factored.final), get(stored.final),
                  1e-9 * (1.0 + std::abs(get(stored.final))));
    }
    if (c.mask) {
      for (Index i = 0; i < ny; ++i) {
        for (Index k = 0; k < nx; ++k) {
          if (mask(i, k) == 0) {
            ASSERT_EQ(factored.plan(i, k), 0.0) << i << "," << k;
          }
        }
      }
      for (const FixedRow& r : fixed) {
        EXPECT_EQ(factored.plan(r.row, r.column), 1.0 / static_cast<double>(ny));
        EXPECT_EQ(factored.plan.row(r.row).sum(), 1.0 / static_cast<double>(ny));
      }
    }
    EXPECT_LT((factored.plan.rowwise().sum() - uniform(ny)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(FactoredPlan, FloatAgreesWithDouble) {
  const Problem p = make_problem(90, 75, 6);
  const Index ny = p.DY.rows(), nx = p.DX.rows();
  FsugwOptions o;
  o.record_trace = false;
  const FsugwResult<double> d = solve_factored_path(p);
  LowRankFactors<float> lf{p.lr.U_Y.cast<float>(), p.lr.W_Y.cast<float>(), p.lr.U_X.cast<float>(),
                           p.lr.W_X.cast<float>()};
  const FsugwResult<float> f = solve_fsugw<float>(
      p.DY.cast<float>(), p.DX.cast<float>(), p.C.cast<float>(), uniform(ny).cast<float>(),
      uniform(nx).cast<float>(), o, nullptr, nullptr, {}, &lf);
  ASSERT_TRUE(d.ok() && f.ok()) << f.brief_report();
  EXPECT_LT((f.plan.cast<double>() - d.plan).cwiseAbs().maxCoeff() / d.plan.maxCoeff(), 1e-4);
  EXPECT_NEAR(f.final.objective, d.final.objective, 1e-4 * std::abs(d.final.objective));
}

// The reuse rounds' plan, independently: log T_n - gamma (C' - C) with gamma = s kappa (1 - alpha)
// sum_{t < n} (1 - s eps)^t, masked entries kept at zero, rows projected onto a.
MatrixXd corrected_plan(const FsugwResult<double>& r, const FsugwOptions& o, const MatrixXd& C_old,
                        const MatrixXd& C_new, const VectorXd& a) {
  const double keep = 1.0 - r.step * o.epsilon;
  double geometric = 0, power = 1;
  for (int t = 0; t < r.iterations; ++t) geometric += power, power *= keep;
  const double gamma = r.step * r.kappa * (1.0 - o.alpha) * geometric;
  MatrixXd out = MatrixXd::Zero(r.plan.rows(), r.plan.cols());
  for (Index i = 0; i < out.rows(); ++i) {
    double mx = -INFINITY;
    for (Index k = 0; k < out.cols(); ++k) {
      if (r.plan(i, k) > 0)
        mx = std::max(mx, std::log(r.plan(i, k)) - gamma * (C_new(i, k) - C_old(i, k)));
    }
    double sum = 0;
    for (Index k = 0; k < out.cols(); ++k) {
      if (r.plan(i, k) > 0) {
        out(i, k) = std::exp(std::log(r.plan(i, k)) - gamma * (C_new(i, k) - C_old(i, k)) - mx);
        sum += out(i, k);
      }
    }
    out.row(i) *= a(i) / sum;
  }
  return out;
}

TEST(FactoredPlan, PlanFromFactorsIsTheCostCorrectedPlan) {
  const Problem p = make_problem(90, 75, 7);
  const Index ny = p.DY.rows(), nx = p.DX.rows();
  const VectorXd a = uniform(ny);
  PlanMask mask = PlanMask::Ones(ny, nx);
  mask.block(30, 5, 10, 20).setZero();
  const std::vector<FixedRow> fixed = {{12, 40}};
  MatrixXd warm = test::random_matrix(static_cast<int>(ny), static_cast<int>(nx), 3, 0.1, 1.0);
  for (const bool with_warm : {false, true}) {
    SCOPED_TRACE(with_warm ? "warm start" : "cold start");
    FsugwOptions o;
    o.record_trace = false;
    const MatrixXd* init = with_warm ? &warm : nullptr;
    const FsugwResult<double> r =
        solve_fsugw<double>(p.DY, p.DX, p.C, a, uniform(nx), o, init, &mask, fixed, &p.lr);
    ASSERT_TRUE(r.ok()) << r.brief_report();
    // The same cost gives the solved plan back.
    const MatrixXd same =
        plan_from_factors<double>(r.factored, p.lr.W_X, p.C, a, init, &mask, fixed);
    ASSERT_EQ(same.rows(), ny);
    EXPECT_LT((same - r.plan).cwiseAbs().maxCoeff() / r.plan.maxCoeff(), 1e-12);
    // A new cost (the next round's output moved) gives the cost-corrected plan.
    const MatrixXd C_new =
        p.C + 0.05 * test::random_matrix(static_cast<int>(ny), static_cast<int>(nx), 4, 0.0, 1.0);
    const MatrixXd moved =
        plan_from_factors<double>(r.factored, p.lr.W_X, C_new, a, init, &mask, fixed);
    const MatrixXd reference = corrected_plan(r, o, p.C, C_new, a);
    EXPECT_LT((moved - reference).cwiseAbs().maxCoeff() / reference.maxCoeff(), 1e-9);
    EXPECT_GT((moved - r.plan).cwiseAbs().maxCoeff() / r.plan.maxCoeff(), 1e-3);  // it did move
    EXPECT_EQ(moved(12, 40), a(12));
    EXPECT_EQ(moved(35, 10), 0.0);
  }
}

TEST(FactoredPlan, ShapesThatDoNotFitGiveAnEmptyPlan) {
  const Problem p = make_problem(40, 35, 8);
  const Index ny = p.DY.rows();
  const FsugwResult<double> r = solve_factored_path(p);
  ASSERT_TRUE(r.ok());
  ASSERT_FALSE(r.factored.empty());
  EXPECT_EQ(plan_from_factors<double>(FactoredPlan<double>{}, p.lr.W_X, p.C, uniform(ny)).size(),
            0);
  EXPECT_EQ(plan_from_factors<double>(r.factored, p.lr.W_Y, p.C, uniform(ny)).size(), 0);
  EXPECT_EQ(plan_from_factors<double>(r.factored, p.lr.W_X, p.C.topRows(3), uniform(ny)).size(), 0);
  EXPECT_EQ(plan_from_factors<double>(r.factored, p.lr.W_X, p.C, uniform(ny + 1)).size(), 0);
  const std::vector<FixedRow> outside = {{ny, 0}};
  EXPECT_EQ(
      plan_from_factors<double>(r.factored, p.lr.W_X, p.C, uniform(ny), nullptr, nullptr, outside)
          .size(),
      0);
  const PlanMask small = PlanMask::Ones(2, 2);
  EXPECT_EQ(
      plan_from_factors<double>(r.factored, p.lr.W_X, p.C, uniform(ny), nullptr, &small).size(), 0);
}

}  // namespace
}  // namespace mamm::ot
