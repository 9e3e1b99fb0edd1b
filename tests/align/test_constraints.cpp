// Keyframes, loops, cancellation and validation of the alignment.
#include <gtest/gtest.h>

#include "align_test_util.hpp"
#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/patch/patches.hpp"

using namespace mamm;

namespace {
// A small, fast schedule for constraint tests (the outcome tests use the defaults).
align::AlignOptions quick() {
  align::AlignOptions o;
  o.stages = 3;
  o.rounds = 8;
  return o;
}
double frame_jump(const Eigen::MatrixXd& X, Eigen::Index a, Eigen::Index b) {
  return (X.row(a) - X.row(b)).norm();
}
}  // namespace

TEST(AlignConstraints, LoopClosesWithoutAPop) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  align::AlignOptions o = quick();
  o.loop = true;
  const Eigen::MatrixXd Y = test::sine(150, 50.0);  // three whole periods, so the control loops
  const align::AlignResult r = align::align(X, Y, o);
  ASSERT_TRUE(r.ok()) << r.message;
  double largest = 0;
  for (Eigen::Index f = 1; f < X.rows(); ++f) largest = std::max(largest, frame_jump(X, f - 1, f));
  const Eigen::Index last = r.output.rows() - 1;
  EXPECT_LE(frame_jump(r.output, last, 0), largest);
  // Root displacement is part of the features: the seam is continuous in root velocity too.
  EXPECT_LE((r.output.row(last).head<3>() - r.output.row(0).head<3>()).norm(),
            (X.topRows(X.rows() - 1).leftCols<3>() - X.bottomRows(X.rows() - 1).leftCols<3>())
                .rowwise()
                .norm()
                .maxCoeff());
}

TEST(AlignConstraints, HardKeyframeHoldsTheKeyedPose) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y = test::sine(120, 40.0);
  align::Constraints c;
  c.hard.push_back({60, 30});
  const align::AlignResult r = align::align(X, Y, quick(), c);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT((r.output.row(60) - X.row(30)).cwiseAbs().maxCoeff(), 1e-4);
  // The plan row of the keyed patch is one-hot on the keyed original patch.
  const Eigen::Index row = 60 - 5, col = 30 - 5;
  EXPECT_NEAR(r.plan(row, col) * static_cast<double>(r.plan.rows()), 1.0, 1e-9);
}

TEST(AlignConstraints, SoftKeyframePullsTowardsItsPose) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y = test::sine(120, 40.0);
  const int keyed_time = 30, keyed_frame = 70;
  const align::AlignResult plain = align::align(X, Y, quick());
  align::Constraints c;
  c.soft.push_back({keyed_time, Eigen::VectorXd(), keyed_frame, 1.0});
  const align::AlignResult keyed = align::align(X, Y, quick(), c);
  ASSERT_TRUE(plain.ok() && keyed.ok()) << keyed.message;
  auto near = [&](const Eigen::MatrixXd& out) {
    double d = 0;
    for (int t = keyed_time - 3; t <= keyed_time + 3; ++t)
      d += (out.row(t) - X.row(keyed_frame)).norm();
    return d;
  };
  EXPECT_LT(near(keyed.output), near(plain.output));
}

TEST(AlignConstraints, NegativeKeyframeRemovesItsFrames) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  const Eigen::MatrixXd Y = test::sine(120, 40.0);
  align::Constraints c;
  c.negative.push_back({40, 60});
  const align::AlignResult r = align::align(X, Y, quick(), c);
  ASSERT_TRUE(r.ok()) << r.message;
  // No plan mass on original patches overlapping frames 40..60 (patches 30..60).
  EXPECT_EQ(r.plan.middleCols(30, 31).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::VectorXi nearest = align::nearest_rows(r.output, X);
  int inside = 0;
  for (Eigen::Index t = 0; t < nearest.size(); ++t) inside += nearest[t] >= 45 && nearest[t] <= 55;
  EXPECT_EQ(inside, 0);
}

TEST(AlignConstraints, CancellationStopsTheRun) {
  MAMM_REQUIRE_SHARED();
  const Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  int calls = 0;
  const align::AlignResult r =
      align::align(X, test::sine(100, 30.0), quick(), {}, [&](const align::Progress& p) {
        EXPECT_GE(p.fraction, 0.0);
        EXPECT_LE(p.fraction, 1.0);
        return ++calls < 3;
      });
  EXPECT_EQ(r.status, align::AlignStatus::Cancelled);
  EXPECT_EQ(calls, 3);
}

TEST(AlignConstraints, InvalidInputIsAStatusWithAMessage) {
  const Eigen::MatrixXd X = Eigen::MatrixXd::Random(50, 4);
  const Eigen::MatrixXd Y = Eigen::MatrixXd::Random(40, 1);
  align::AlignOptions o;
  o.alpha = 2;
  o.patch = 4;
  align::AlignResult r = align::align(X, Y, o);
  EXPECT_EQ(r.status, align::AlignStatus::InvalidInput);
  EXPECT_EQ(r.message,
            "alpha must be in [0, 1] (got 2.000000); patch must be odd, from 3 to 61 (got 4)");
  r = align::align(X, Y.topRows(5));
  EXPECT_EQ(r.message, "the control has 5 frames, fewer than one patch of 11");
  align::Constraints c;
  c.hard.push_back({10, 900});
  r = align::align(X, Y, {}, c);
  EXPECT_EQ(r.message, "hard keyframe 1: frame 900 is outside the original's frames 0..49");
  Eigen::MatrixXd bad = Y;
  bad(3, 0) = std::nan("");
  EXPECT_EQ(align::align(X, bad).message, "the control contains NaN or infinity");
}

TEST(AlignThreads, OutputIsBitIdenticalForAnyThreadCount) {
  MAMM_REQUIRE_SHARED();
  // 240 x 678 patches at the final stage: above the solver's threading threshold (2^17 entries).
  const Eigen::MatrixXd X = test::features(test::clip("cmu_mb/01_01.bvh"));
  const Eigen::MatrixXd Y = test::sine(250, 50.0);
  for (const align::Schedule s : {align::Schedule::Fast, align::Schedule::Exact}) {
    SCOPED_TRACE(align::to_string(s));
    align::AlignOptions o;
    o.schedule = s;
    o.stages = 2;
    o.rounds = 3;
    if (s == align::Schedule::Exact) o.solver_iterations = 5;  // exact GEMMs at this size are slow
    o.threads = 1;
    const align::AlignResult one = align::align(X, Y, o);
    o.threads = 2;
    const align::AlignResult two = align::align(X, Y, o);
    ASSERT_TRUE(one.ok() && two.ok()) << one.message << two.message;
    ASSERT_GE(one.plan.size(), 1 << 17);
    EXPECT_TRUE(one.output == two.output) << (one.output - two.output).cwiseAbs().maxCoeff();
    EXPECT_TRUE(one.plan == two.plan);
    // The quality figures of the report, computed on several threads: the same numbers.
    const align::Quality q1 = align::quality(X, one.output, Y, o.patch, false, 1);
    const align::Quality q2 = align::quality(X, one.output, Y, o.patch, false, 2);
    EXPECT_EQ(q1.structure, q2.structure);
    EXPECT_EQ(q1.fidelity, q2.fidelity);
    EXPECT_EQ(q1.spread, q2.spread);
    EXPECT_GT(q1.structure, 0.0);
  }
  align::AlignOptions bad;
  bad.threads = 65;
  EXPECT_EQ(bad.validate(), "threads must be from 0 (one per core) to 64 (got 65)");
  bad.threads = -1;
  EXPECT_EQ(bad.validate(), "threads must be from 0 (one per core) to 64 (got -1)");
  const align::AlignOptions automatic;
  EXPECT_EQ(automatic.threads, 0);
  EXPECT_GE(automatic.thread_count(), 1);
  EXPECT_LE(automatic.thread_count(), 8);
}

TEST(AlignPrecision, SingleKeepsJointPositionsWithin1e3OfDouble) {
  // Single precision keeps the arithmetic (issue 7's first tolerance): the output motion's joint
  // positions stay within 1e-3 of the skeleton height of the double-precision run, for both
  // schedules, and Auto means single for fast, double for exact.
  MAMM_REQUIRE_SHARED();
  const motion::Motion m = test::clip("cmu_cc/007_04.bvh");
  const motion::FeatureLayout layout = motion::feature_layout(m);
  const Eigen::MatrixXd X = motion::encode(m, layout);
  const Eigen::MatrixXd Y = test::sine(300, 60.0);
  const double height = m.skeleton.rest_extent();
  for (const align::Schedule s : {align::Schedule::Fast, align::Schedule::Exact}) {
    SCOPED_TRACE(align::to_string(s));
    align::AlignOptions o;
    o.schedule = s;
    if (s == align::Schedule::Exact) {
      o.stages = 3;  // the exact schedule in full takes seconds; three stages show the same thing
      EXPECT_FALSE(o.single_precision());
    } else {
      EXPECT_TRUE(o.single_precision());
    }
    o.precision = align::Precision::Double;
    const align::AlignResult d = align::align(X, Y, o);
    o.precision = align::Precision::Single;
    const align::AlignResult f = align::align(X, Y, o);
    ASSERT_TRUE(d.ok() && f.ok()) << d.message << f.message;
    const Eigen::MatrixXd pd = motion::forward_kinematics(motion::decode(d.output, layout, m));
    const Eigen::MatrixXd pf = motion::forward_kinematics(motion::decode(f.output, layout, m));
    const double worst = (pd - pf).cwiseAbs().maxCoeff() / height;
    EXPECT_LT(worst, 1e-3) << "largest joint-position difference " << worst
                           << " of the skeleton height";
    std::printf(
        "%s: largest joint-position difference single vs double %.2e of the skeleton height\n",
        align::to_string(s), worst);
    EXPECT_FALSE(pd == pf);  // it did run in single precision
  }
}

TEST(AlignQuality, OutputWeightsGiveTheOutputAndTheSameFigures) {
  // The fast schedule keeps the final blend's frame weights F when the original has fewer frames
  // than channels (the 100-joint CC rig): output = F X bit for bit, the keyed frames one-hot, and
  // quality() through F and X's Gram matrix gives the figures quality() gives from the frames.
  MAMM_REQUIRE_SHARED();
  Eigen::MatrixXd X = test::features(test::clip("cmu_cc/007_04.bvh"));
  if (X.rows() >= X.cols()) X = X.topRows(X.cols() / 2).eval();
  ASSERT_LT(X.rows(), X.cols());
  for (const bool loop : {false, true}) {
    align::AlignOptions o = quick();
    o.loop = loop;
    const Eigen::MatrixXd Y = test::sine(150, 50.0);
    align::Constraints c;
    c.hard.push_back({60, 30});
    const align::AlignResult r = align::align(X, Y, o, c);
    ASSERT_TRUE(r.ok()) << r.message;
    const Eigen::MatrixXd& F = r.output_weights;
    ASSERT_EQ(F.rows(), r.output.rows());
    ASSERT_EQ(F.cols(), X.rows());
    EXPECT_EQ((patch::blend_product(F, X, 2) - r.output).cwiseAbs().maxCoeff(), 0.0) << loop;
    EXPECT_LT((F.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12) << loop;
    for (int t = -5; t <= 5; ++t) {  // the keyed patch: exactly the original's frames
      EXPECT_EQ((r.output.row(60 + t) - X.row(30 + t)).cwiseAbs().maxCoeff(), 0.0) << t;
    }
    const align::QualityReference ref = align::quality_reference(X, o.patch, 2);
    ASSERT_GT(ref.gram.size(), 0);
    const align::Quality by_frames = align::quality(X, r.output, Y, o.patch, loop, 1);
    // To rounding: |a|^2 + |b|^2 - 2 a.b leaves ~1e-16 |x|^2 of noise either way, whose square
    // root is all that remains of the distance between equal patches (the keyed ones).
    for (const int threads : {1, 2}) {
      const align::Quality by_gram = align::quality(ref, r.output, Y, loop, threads, &F);
      EXPECT_NEAR(by_gram.structure, by_frames.structure, 1e-7 * std::abs(by_frames.structure));
      EXPECT_NEAR(by_gram.spread, by_frames.spread, 1e-7 * by_frames.spread);
      EXPECT_NEAR(by_gram.fidelity, by_frames.fidelity, 1e-7 * by_frames.fidelity);
      EXPECT_EQ(by_gram.static_frames, by_frames.static_frames);
      EXPECT_EQ(by_gram.jitter, by_frames.jitter);
    }
    // Weights that do not describe the output (rows not summing to 1) are not used.
    const Eigen::MatrixXd half = 0.5 * F;
    const align::Quality ignored = align::quality(ref, r.output, Y, loop, 1, &half);
    EXPECT_EQ(ignored.fidelity, by_frames.fidelity);
  }
}
