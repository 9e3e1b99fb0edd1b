#include <gtest/gtest.h>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/resample.hpp"
#include "test_data.hpp"

using namespace mamm;

TEST(Resample, DecimationOf120FpsMatchesEveryFourthFrame) {
  const auto path = test::shared_data() / "motion/cmu_mb/01_01.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP();
  const motion::Motion m = io::read_bvh(path.string());
  ASSERT_EQ(m.fps, 120.0);  // ".0083333" is read as 120 fps
  const motion::Motion r = motion::resample(m, 30.0);
  EXPECT_EQ(r.fps, 30.0);
  EXPECT_EQ(r.frames(), (m.frames() - 1) / 4 + 1);
  const Eigen::MatrixXd a = motion::forward_kinematics(m);
  const Eigen::MatrixXd b = motion::forward_kinematics(r);
  for (int k = 0; k < r.frames(); ++k) {
    EXPECT_LT((a.row(4 * k) - b.row(k)).cwiseAbs().maxCoeff(), 1e-9) << "frame " << k;
  }
}

TEST(Resample, UpsamplingSlerpsHalfway) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::Motion r = motion::resample(m, 60.0);
  EXPECT_EQ(r.frames(), 2 * (m.frames() - 1) + 1);
  for (int f : {0, 10, 100}) {
    for (int j = 0; j < m.joints(); ++j) {
      const Eigen::Quaterniond mid = m.rotation(f, j).slerp(0.5, m.rotation(f + 1, j));
      EXPECT_LT(mid.angularDistance(r.rotation(2 * f + 1, j)), 1e-9);
      EXPECT_LT(m.rotation(f, j).angularDistance(r.rotation(2 * f, j)), 1e-9);
    }
    EXPECT_LT((r.translation(2 * f + 1, 0) - 0.5 * (m.translation(f, 0) + m.translation(f + 1, 0)))
                  .norm(),
              1e-9);
  }
  // Offsets of joints without position channels stay exact.
  EXPECT_EQ(r.translation(17, 3), m.skeleton.joints[3].offset);
}

TEST(Resample, RejectsNonPositiveRate) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  EXPECT_THROW(motion::resample(m, 0.0), std::invalid_argument);
  EXPECT_THROW(motion::resample(m, -5.0), std::invalid_argument);
}
