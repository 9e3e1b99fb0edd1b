#include <gtest/gtest.h>

#include <random>

#include "mamm/patch/patches.hpp"

using mamm::patch::PatchSpec;
namespace patch = mamm::patch;

namespace {
Eigen::MatrixXd random_frames(int n, int c, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd x(n, c);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < c; ++j) x(i, j) = g(rng) + 0.05 * i;  // a drift, so patches differ
  }
  return x;
}

Eigen::MatrixXd brute_distances(const Eigen::MatrixXd& pa, const Eigen::MatrixXd& pb) {
  Eigen::MatrixXd d(pa.rows(), pb.rows());
  for (Eigen::Index i = 0; i < pa.rows(); ++i) {
    for (Eigen::Index k = 0; k < pb.rows(); ++k) d(i, k) = (pa.row(i) - pb.row(k)).norm();
  }
  return d;
}

TEST(Patches, SinglePrecisionCostAndBlendMatchDouble) {
  // The fast schedule's float W cost and blend against the double ones: a random plan over
  // linear and circular outputs, relative agreement to float rounding.
  const Eigen::MatrixXd a = random_frames(70, 6, 11), b = random_frames(55, 6, 12);
  for (const bool circular : {false, true}) {
    const PatchSpec sa{11, circular}, sb{11, false};
    const Eigen::MatrixXd ref = 0.25 * patch::distances(a, sa, b, sb);
    const Eigen::MatrixXf f = patch::scaled_distances_f(a, sa, b, sb, 0.25);
    ASSERT_EQ(f.rows(), ref.rows());
    ASSERT_EQ(f.cols(), ref.cols());
    EXPECT_LT((f.cast<double>() - ref).cwiseAbs().maxCoeff(), 1e-6 * ref.maxCoeff()) << circular;
    const Eigen::MatrixXd w = random_frames(sa.count(70), sb.count(55), 13).cwiseAbs();
    const Eigen::MatrixXd out = patch::blend(w, b, sb, 70, sa);
    const Eigen::MatrixXf outf = patch::blend(Eigen::MatrixXf(w.cast<float>()),
                                              Eigen::MatrixXf(b.cast<float>()), sb, 70, sa);
    EXPECT_LT((outf.cast<double>() - out).cwiseAbs().maxCoeff(), 1e-5 * b.cwiseAbs().maxCoeff())
        << circular;
  }
  EXPECT_THROW(patch::scaled_distances_f(a, PatchSpec{11, false}, b, PatchSpec{9, false}, 1.0),
               std::invalid_argument);
}

}  // namespace

TEST(Patches, CountsAndFrames) {
  const PatchSpec lin{11, false}, circ{11, true};
  EXPECT_EQ(lin.count(100), 90);
  EXPECT_EQ(circ.count(100), 100);
  EXPECT_EQ(lin.count(5), 0);
  EXPECT_EQ(circ.frame(0, 0, 100), 95);  // centred on frame 0: starts 5 frames before, wrapping
  EXPECT_EQ(circ.frame(0, 5, 100), 0);
  EXPECT_EQ(lin.patch_at(50, 100), 45);
  EXPECT_EQ(lin.patch_at(2, 100), 0);
  EXPECT_EQ(lin.patch_at(99, 100), 89);
}

TEST(Patches, ExtractIsFrameMajor) {
  const Eigen::MatrixXd x = random_frames(20, 3, 1);
  const Eigen::MatrixXd p = patch::extract(x, PatchSpec{5, false});
  ASSERT_EQ(p.rows(), 16);
  ASSERT_EQ(p.cols(), 15);
  EXPECT_EQ(p.block(7, 6, 1, 3), x.row(9));  // patch 7, frame 2 = frame 9
}

TEST(Patches, FrameDistanceIdentityMatchesFlattenedPatches) {
  const Eigen::MatrixXd a = random_frames(40, 4, 2);
  const Eigen::MatrixXd b = random_frames(33, 4, 3);
  for (bool ca : {false, true}) {
    for (bool cb : {false, true}) {
      const PatchSpec sa{7, ca}, sb{7, cb};
      const Eigen::MatrixXd fast = patch::distances(a, sa, b, sb);
      const Eigen::MatrixXd ref = brute_distances(patch::extract(a, sa), patch::extract(b, sb));
      ASSERT_EQ(fast.rows(), ref.rows());
      ASSERT_EQ(fast.cols(), ref.cols());
      EXPECT_LT((fast - ref).cwiseAbs().maxCoeff(), 1e-9 * ref.maxCoeff()) << ca << cb;
    }
  }
  const Eigen::MatrixXd self = patch::self_distances(a, PatchSpec{7, false});
  EXPECT_EQ(self, self.transpose());
  EXPECT_EQ(self.diagonal().cwiseAbs().maxCoeff(), 0.0);
}

TEST(Patches, DiagonalPlanBlendsBackTheOriginal) {
  const Eigen::MatrixXd x = random_frames(30, 5, 4);
  const PatchSpec s{11, false};
  const int l = s.count(30);
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(l, l) / l;  // rows sum to 1/L
  EXPECT_LT((patch::blend(identity, x, s, 30, s) - x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Patches, CircularBlendFoldsTheEnds) {
  // A circular output of 30 frames whose every patch copies original patch 4: each output frame f
  // averages original frames 4 + t over the patches covering it, the same for every frame.
  const Eigen::MatrixXd x = random_frames(40, 2, 5);
  const PatchSpec sx{5, false}, sy{5, true};
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(30, sx.count(40));
  w.col(4).setOnes();
  const Eigen::MatrixXd out = patch::blend(w, x, sx, 30, sy);
  const Eigen::RowVectorXd mean = x.middleRows(4, 5).colwise().mean();
  for (int f = 0; f < 30; ++f) EXPECT_LT((out.row(f) - mean).norm(), 1e-12);
  // Frame weights are convex combinations.
  const Eigen::MatrixXd fw = patch::blend_weights(w, 40, sx, 30, sy);
  EXPECT_LT((fw.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
}

TEST(Patches, BlendAveragesOverlappingPatches) {
  // Two output patches of 3 frames over 4 frames: frames 1 and 2 are covered twice.
  const Eigen::MatrixXd x = (Eigen::MatrixXd(6, 1) << 0, 1, 2, 3, 4, 5).finished();
  const PatchSpec s{3, false};
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(2, 4);
  w(0, 0) = 1;  // frames 0,1,2 of x
  w(1, 3) = 1;  // frames 3,4,5 of x
  const Eigen::MatrixXd out = patch::blend(w, x, s, 4, s);
  EXPECT_DOUBLE_EQ(out(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(out(1, 0), 0.5 * (1 + 3));
  EXPECT_DOUBLE_EQ(out(2, 0), 0.5 * (2 + 4));
  EXPECT_DOUBLE_EQ(out(3, 0), 5.0);
}

TEST(Patches, DistancesFromSquaredMatchDistances) {
  // Patch distances from a given squared frame-distance matrix equal distances() from the frames
  // (linear and circular specs on either side, several chunks of columns, 1 and 2 threads).
  const Eigen::MatrixXd a = random_frames(300, 7, 21), b = random_frames(170, 7, 22);
  const Eigen::MatrixXd d2 = patch::squared_frame_distances(a, b);
  for (const bool ca : {false, true}) {
    for (const bool cb : {false, true}) {
      const PatchSpec sa{11, ca}, sb{11, cb};
      const Eigen::MatrixXd ref = patch::distances(a, sa, b, sb);
      for (const int threads : {1, 2}) {
        const Eigen::MatrixXd d = patch::distances_from_squared(d2, sa, sb, threads);
        ASSERT_EQ(d.rows(), ref.rows());
        ASSERT_EQ(d.cols(), ref.cols());
        EXPECT_LT((d - ref).cwiseAbs().maxCoeff(), 1e-12 * ref.maxCoeff()) << ca << cb;
      }
    }
  }
  EXPECT_THROW(patch::distances_from_squared(d2, PatchSpec{11, false}, PatchSpec{9, false}),
               std::invalid_argument);
}

TEST(Patches, BlendIsItsWeightsTimesTheFrames) {
  // blend() = blend_product(blend_weights()) bit for bit, for 1 and 3 threads; rows sum to 1.
  const Eigen::MatrixXd x = random_frames(260, 5, 31);
  for (const bool circular : {false, true}) {
    const PatchSpec sx{11, false}, so{11, circular};
    const int frames_out = 301;
    const Eigen::MatrixXd w = random_frames(so.count(frames_out), sx.count(260), 32).cwiseAbs();
    const Eigen::MatrixXd blended = patch::blend(w, x, sx, frames_out, so, 2);
    for (const int threads : {1, 3}) {
      const Eigen::MatrixXd f = patch::blend_weights(w, 260, sx, frames_out, so, threads);
      EXPECT_LT((f.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
      EXPECT_EQ((patch::blend_product(f, x, threads) - blended).cwiseAbs().maxCoeff(), 0.0)
          << circular << threads;
    }
  }
  EXPECT_THROW(patch::blend_product(Eigen::MatrixXd::Ones(3, 4), x), std::invalid_argument);
}
