// realign(): re-alignment after an edit, started at the final stage from the previous plan.
// Compared with a full align() of the edited control on a real CMU walk.
#include <gtest/gtest.h>

#include "align_test_util.hpp"
#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"

using namespace mamm;

namespace {

// The slow sine with a local edit: frames [140, 170) pushed up by a half-sine bump, as when a
// few points of a drawn curve are moved.
Eigen::MatrixXd edited(const Eigen::MatrixXd& y, double bump) {
  Eigen::MatrixXd e = y;
  for (int t = 140; t < 170; ++t) e(t, 0) += bump * std::sin(M_PI * (t - 140) / 30.0);
  return e;
}

align::WarmStart ws(const Eigen::MatrixXd& plan, const Eigen::MatrixXd& control = {},
                    int rounds = 3) {
  align::WarmStart w;
  w.plan = plan;
  w.control = control;
  w.rounds = rounds;
  return w;
}

double rms(const Eigen::MatrixXd& a) {
  return std::sqrt(a.squaredNorm() / static_cast<double>(a.size()));
}

}  // namespace

TEST(WarmStart, SmallEditStaysAsGoodAsAFullAlignmentAtAFractionOfTheWork) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y0 = test::sine(300, 60.0);
  const align::AlignResult first = align::align(X, Y0);
  ASSERT_TRUE(first.ok()) << first.message;

  const Eigen::MatrixXd Y1 = edited(Y0, 0.6);
  const align::AlignResult cold = align::align(X, Y1);
  const align::AlignResult warm = align::realign(X, Y1, ws(first.plan, Y0), {});
  ASSERT_TRUE(cold.ok()) << cold.message;
  ASSERT_TRUE(warm.ok()) << warm.message;
  EXPECT_TRUE(warm.warm_started) << warm.warm_message;
  EXPECT_FALSE(cold.warm_started);
  ASSERT_EQ(warm.output.rows(), 300);
  ASSERT_EQ(warm.plan.rows(), cold.plan.rows());
  ASSERT_EQ(warm.plan.cols(), cold.plan.cols());
  // One full solve of 12 mirror-descent iterations, then two reuse rounds (no GW gradient).
  EXPECT_EQ(warm.gw_evaluations, 12);
  EXPECT_EQ(cold.gw_evaluations, 1725);
  EXPECT_EQ(warm.stages.size(), 1u);

  const align::Quality qc = align::quality(X, cold.output, Y1, 11, false);
  const align::Quality qw = align::quality(X, warm.output, Y1, 11, false);
  // Heading-invariant features: 0.814 warm vs 0.875 cold on this case (0.06 apart; 0.03 with the
  // first feature convention).
  EXPECT_GE(qw.structure, qc.structure - 0.07)
      << "warm " << qw.structure << " cold " << qc.structure;
  EXPECT_LE(qw.fidelity, qc.fidelity * 1.2 + 0.01)
      << "warm " << qw.fidelity << " cold " << qc.fidelity;
  EXPECT_GT(qw.spread, 0.3);
  const double period = align::dominant_period(warm.output);
  EXPECT_NEAR(period, 60.0, 6.0);
  // The edit moved the output: it is not the previous output returned unchanged.
  EXPECT_GT(rms(warm.output - first.output), 1e-3 * rms(first.output));
}

TEST(WarmStart, ALongerControlTakesTheRowsOfTheNearestPreviousPatches) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y0 = test::sine(300, 40.0);
  const align::AlignResult first = align::align(X, Y0);
  ASSERT_TRUE(first.ok()) << first.message;
  const Eigen::MatrixXd Y = test::sine(340, 40.0);  // the curve drawn on for 40 more frames
  const align::AlignResult warm = align::realign(X, Y, ws(first.plan, Y0), {});
  ASSERT_TRUE(warm.ok()) << warm.message;
  EXPECT_TRUE(warm.warm_started) << warm.warm_message;
  ASSERT_EQ(warm.output.rows(), 340);
  EXPECT_EQ(warm.plan.rows(), 340 - 11 + 1);
  EXPECT_NEAR(align::dominant_period(warm.output), 40.0, 4.0);
  const align::Quality q = align::quality(X, warm.output, Y, 11, false);
  EXPECT_GE(q.structure, 0.75);
  EXPECT_GT(q.spread, 0.3);
  // Without the previous control the rows are resampled in time (a stretch, the wrong guess for
  // an extension): still a warm start of the right shape, the solver has more to undo.
  const align::AlignResult stretched = align::realign(X, Y, ws(first.plan), {});
  ASSERT_TRUE(stretched.ok() && stretched.warm_started) << stretched.message;
  EXPECT_EQ(stretched.plan.rows(), 340 - 11 + 1);
}

TEST(WarmStart, RepeatedRealignmentsDoNotDrift) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y = test::sine(300, 60.0);
  const align::AlignResult first = align::align(X, Y);
  ASSERT_TRUE(first.ok()) << first.message;
  const double q0 = align::quality(X, first.output, Y, 11, false).structure;
  Eigen::MatrixXd plan = first.plan;
  for (int i = 0; i < 6; ++i) {
    const align::AlignResult r = align::realign(X, Y, ws(plan, Y), {});
    ASSERT_TRUE(r.ok() && r.warm_started) << r.message << " / " << r.warm_message;
    const align::Quality q = align::quality(X, r.output, Y, 11, false);
    EXPECT_GE(q.structure, q0 - 0.03) << "after " << i + 1 << " re-alignments";
    EXPECT_GT(q.spread, 0.3);
    plan = r.plan;
  }
}

TEST(WarmStart, HardKeyframeHoldsInAWarmStart) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y = test::sine(300, 60.0);
  const align::AlignResult first = align::align(X, Y);
  ASSERT_TRUE(first.ok()) << first.message;
  align::Constraints c;
  c.hard.push_back({150, 100});  // control frame 150 shows original frame 100
  const align::AlignResult r = align::realign(X, edited(Y, 0.4), ws(first.plan, Y), {}, c);
  ASSERT_TRUE(r.ok() && r.warm_started) << r.message;
  // The keyed frame and its patch are the original's frames exactly.
  for (int t = -5; t <= 5; ++t) {
    EXPECT_LT((r.output.row(150 + t) - X.row(100 + t)).norm(), 1e-9) << "offset " << t;
  }
}

TEST(WarmStart, AnUnusablePlanFallsBackToTheFullAlignment) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh", 200));
  const Eigen::MatrixXd Y = test::sine(120, 40.0);
  const align::AlignResult cold = align::align(X, Y);
  ASSERT_TRUE(cold.ok()) << cold.message;
  const Eigen::MatrixXd wrong = Eigen::MatrixXd::Constant(110, 150, 1.0);  // 150 != 102 patches
  const align::AlignResult r = align::realign(X, Y, ws(wrong), {});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_FALSE(r.warm_started);
  EXPECT_EQ(r.warm_message,
            "full alignment: the previous plan has 150 columns, the original has 102 patches");
  EXPECT_EQ(r.gw_evaluations, cold.gw_evaluations);
  EXPECT_EQ(r.output, cold.output);  // the same deterministic computation
  Eigen::MatrixXd bad = cold.plan;
  bad(3, 4) = std::nan("");
  const align::AlignResult n = align::realign(X, Y, ws(bad), {});
  EXPECT_FALSE(n.warm_started);
  EXPECT_EQ(n.warm_message, "full alignment: the previous plan has negative or non-finite entries");
  const align::AlignResult z = align::realign(X, Y, ws(cold.plan, {}, 0), {});
  EXPECT_EQ(z.status, align::AlignStatus::InvalidInput);
  EXPECT_EQ(z.message, "warm start rounds must be from 1 to 1000 (got 0)");
  align::WarmStart w = ws(cold.plan);
  w.iterations = 0;
  EXPECT_EQ(align::realign(X, Y, w, {}).message,
            "warm start iterations must be from 1 to 10000 (got 0)");
}

TEST(WarmStart, LoopAndSoftKeyframesKeepTheirShape) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y0 = test::sine(240, 60.0);
  align::AlignOptions o;
  o.loop = true;
  align::Constraints c;
  c.soft.push_back({60, Eigen::VectorXd(), 20, 1.0});  // original frame 20 around control frame 60
  const align::AlignResult first = align::align(X, Y0, o, c);
  ASSERT_TRUE(first.ok()) << first.message;
  EXPECT_EQ(first.plan.rows(), 240);  // circular: one patch per frame
  const Eigen::MatrixXd Y1 = test::sine(260, 60.0);
  const align::AlignResult warm = align::realign(X, Y1, ws(first.plan, Y0), o, c);
  ASSERT_TRUE(warm.ok() && warm.warm_started) << warm.message << " / " << warm.warm_message;
  EXPECT_EQ(warm.plan.rows(), 260);
  EXPECT_EQ(warm.output.rows(), 260);
  // Still a loop: the last frame leads into the first as smoothly as any two neighbours.
  double step = 0;
  for (int t = 1; t < 260; ++t)
    step = std::max(step, (warm.output.row(t) - warm.output.row(t - 1)).norm());
  EXPECT_LE((warm.output.row(0) - warm.output.row(259)).norm(), 1.5 * step);
  EXPECT_NEAR(align::dominant_period(warm.output), 60.0, 6.0);
}
