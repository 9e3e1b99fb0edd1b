// Alignment outcomes on real CMU clips (ALGORITHM.md §7 and the paper's §5.1).
#include <gtest/gtest.h>

#include "align_test_util.hpp"
#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"

using namespace mamm;

// Every outcome holds for the paper's exact schedule and for the fast default.
class AlignOutcomes : public ::testing::TestWithParam<align::Schedule> {
 protected:
  align::AlignOptions options() const {
    align::AlignOptions o;
    o.schedule = GetParam();
    return o;
  }
};
INSTANTIATE_TEST_SUITE_P(Schedules, AlignOutcomes,
                         ::testing::Values(align::Schedule::Exact, align::Schedule::Fast),
                         [](const auto& test_param) {
                           return std::string(align::to_string(test_param.param));
                         });

TEST_P(AlignOutcomes, WalkFollowsASlowAndAFastSine) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const double own = align::dominant_period(X);
  EXPECT_NEAR(own, 43.3, 2.0);  // the walk's own gait period
  for (double period : {80.0, 22.0}) {
    SCOPED_TRACE(period);
    const Eigen::MatrixXd Y = test::sine(300, period);
    const align::AlignResult r = align::align(X, Y, options());
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(r.output.rows(), 300);
    // Exact: 6 stages x 20 rounds x 25 + 25 (ALGORITHM.md §8). Fast: stages 3-6 solve every
    // third round (7 of 20): (2 x 20 + 4 x 7) x 25 + 25.
    EXPECT_EQ(r.gw_evaluations, GetParam() == align::Schedule::Exact ? 3025 : 1725);
    const double got = align::dominant_period(r.output);
    EXPECT_NEAR(got, period, 0.1 * period) << "output period " << got;
    const align::Quality q = align::quality(X, r.output, Y, 11, false);
    EXPECT_GE(q.structure, 0.7);
    EXPECT_GT(q.spread, 0.3);  // not a frozen output that happens to correlate
  }
}

TEST_P(AlignOutcomes, LabelsPickOneActionPerLabel) {
  MAMM_REQUIRE_SHARED();
  // Two different actions joined: a walk, then punches.
  const Eigen::MatrixXd walk = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd punch = test::features(test::clip("cmu_cc/002_05.bvh", 150));
  Eigen::MatrixXd X(walk.rows() + punch.rows(), walk.cols());
  X << walk, punch;
  const int split = static_cast<int>(walk.rows());
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(300, 2);
  Y.block(0, 0, 100, 1).setOnes();
  Y.block(100, 1, 100, 1).setOnes();
  Y.block(200, 0, 100, 1).setOnes();
  const align::AlignResult r = align::align(X, Y, options());
  ASSERT_TRUE(r.ok()) << r.message;
  const Eigen::VectorXi nearest = align::nearest_rows(r.output, X);
  // Per label: the share of its frames that come from its majority action.
  int majority[2] = {0, 0};
  double purity_sum = 0;
  for (int label = 0; label < 2; ++label) {
    int from_walk = 0, total = 0;
    for (int t = 0; t < 300; ++t) {
      if (Y(t, label) == 1.0) {
        ++total;
        from_walk += nearest[t] < split;
      }
    }
    majority[label] = from_walk * 2 >= total ? 0 : 1;
    purity_sum += std::max(from_walk, total - from_walk);
  }
  const double purity = purity_sum / 300.0;
  EXPECT_GE(purity, 0.9);
  EXPECT_NE(majority[0], majority[1]);
}

TEST_P(AlignOutcomes, MotionToMotionFollowsAKnownTimeWarp) {
  MAMM_REQUIRE_SHARED();
  // CMU 01_01 on the 31-joint skeleton, driven by the same take on the 100-joint skeleton played
  // through a smooth known warp w(t). Each output frame should come from original frame ~w(t).
  const motion::Motion mb = test::clip("cmu_mb/01_01.bvh");
  const motion::Motion cc = motion::resample(
      io::read_bvh((test::shared_data() / "motion/cmu_cc/001_01.bvh").string()), 30.0);
  const int trimmed_mb = motion::leading_outliers(motion::resample(
      io::read_bvh((test::shared_data() / "motion/cmu_mb/01_01.bvh").string()), 30.0));
  const int n = 240;
  const Eigen::MatrixXd X = test::features(mb).topRows(n);
  const Eigen::MatrixXd cc_feat = test::features(cc);
  // w(t) in original frames: slow, then fast (monotone), within the first n frames.
  Eigen::VectorXd w(n);
  for (int t = 0; t < n; ++t) {
    const double u = t / static_cast<double>(n - 1);
    w[t] = (n - 12) * (u + 0.15 * std::sin(2 * M_PI * u) / (2 * M_PI) * 2.0);
  }
  Eigen::MatrixXd Y(n, cc_feat.cols());
  for (int t = 0; t < n; ++t) {
    // cc frame matching mb frame w(t) (both 30 fps, same performance; mb lost `trimmed_mb` frames).
    const double src = std::clamp(w[t] + trimmed_mb, 0.0, static_cast<double>(cc_feat.rows() - 1));
    const int f0 = static_cast<int>(src);
    const int f1 = std::min(f0 + 1, static_cast<int>(cc_feat.rows()) - 1);
    Y.row(t) = (1 - (src - f0)) * cc_feat.row(f0) + (src - f0) * cc_feat.row(f1);
  }
  const align::AlignResult r = align::align(X, Y, options());
  ASSERT_TRUE(r.ok()) << r.message;
  const Eigen::VectorXi nearest = align::nearest_rows(r.output, X);
  std::vector<double> err(n);
  for (int t = 0; t < n; ++t) err[t] = std::abs(nearest[t] - w[t]);
  std::nth_element(err.begin(), err.begin() + n / 2, err.end());
  EXPECT_LE(err[n / 2], 5.0) << "median frame error";
}

TEST_P(AlignOutcomes, PaperTrendsAlphaAndLambda) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y = test::sine(200, 60.0);
  const align::AlignOptions base = options();
  align::AlignOptions gw_only = base;
  gw_only.alpha = 1.0;
  const align::AlignResult r08 = align::align(X, Y, base);
  const align::AlignResult r10 = align::align(X, Y, gw_only);
  ASSERT_TRUE(r08.ok() && r10.ok());
  const align::Quality q08 = align::quality(X, r08.output, Y, 11, false);
  const align::Quality q10 = align::quality(X, r10.output, Y, 11, false);
  // Without the W term (alpha = 1) nothing keeps the output's patches near the original's: it is
  // less faithful. (With the first feature convention this case also froze more at alpha = 1; with
  // the heading-invariant features neither output freezes, static 0.00 and 0.03.)
  EXPECT_GT(q10.fidelity, q08.fidelity) << "alpha = 1 should be less faithful to the original";
  // A very large lambda keeps the output's use of the original closest to uniform (b).
  align::AlignOptions big = base;
  big.lambda = 10.0;
  const align::AlignResult rbig = align::align(X, Y, big);
  ASSERT_TRUE(rbig.ok()) << rbig.message;
  auto column_kl = [](const Eigen::MatrixXd& plan) {
    const Eigen::VectorXd nu = plan.colwise().sum().transpose() / plan.sum();
    const double b = 1.0 / static_cast<double>(nu.size());
    double kl = 0;
    for (Eigen::Index k = 0; k < nu.size(); ++k)
      kl += nu[k] > 0 ? nu[k] * std::log(nu[k] / b) : 0.0;
    return kl;
  };
  EXPECT_LT(column_kl(rbig.plan), column_kl(r08.plan));
}
