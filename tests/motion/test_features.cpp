#include <gtest/gtest.h>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "test_data.hpp"

using namespace mamm;

TEST(Features, LayoutAndScaleFollowAlgorithmDoc) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::FeatureLayout layout = motion::feature_layout(m);
  // 31 joints, all with rotation channels: 3 + 9 * 31 channels.
  EXPECT_EQ(layout.channels(), 3 + 9 * 31);
  // Largest CMU offset is 7.03959 (LeftLeg -> LeftFoot) ... ceil -> 8.
  EXPECT_DOUBLE_EQ(layout.position_scale, 1.0 / std::ceil(m.skeleton.max_offset_length()));
  const Eigen::MatrixXd x = motion::encode(m, layout);
  ASSERT_EQ(x.rows(), m.frames());
  // V_0 = V_1, and V_t is the scaled root displacement.
  EXPECT_EQ(x.row(0).head<3>(), x.row(1).head<3>());
  const Eigen::Vector3d d = m.translation(5, 0) - m.translation(4, 0);
  EXPECT_LT((x.row(5).head<3>().transpose() - layout.position_scale * d).norm(), 1e-12);
  // Each 3x3 block is a rotation matrix, row-major.
  Eigen::Matrix3d r;
  for (int a = 0; a < 3; ++a) r.row(a) = x.block<1, 3>(7, 3 + 9 * 4 + 3 * a);
  EXPECT_LT((r - m.rotation(7, 4).toRotationMatrix()).norm(), 1e-12);
}

TEST(Features, EncodeDecodeReproducesJointPositionsOnEveryClip) {
  const auto files = test::shared_bvh_files();
  if (files.empty()) GTEST_SKIP() << "../shared/data not present";
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const motion::Motion m = io::read_bvh(path.string());
    const motion::FeatureLayout layout = motion::feature_layout(m);
    const motion::Motion back = motion::decode(motion::encode(m, layout), layout, m);
    const Eigen::MatrixXd a = motion::forward_kinematics(m);
    const Eigen::MatrixXd b = motion::forward_kinematics(back);
    // Relative to the skeleton's size: 1e-5.
    EXPECT_LT((a - b).cwiseAbs().maxCoeff() / m.skeleton.rest_extent(), 1e-5);
  }
}

TEST(Features, DecodeProjectsBlendedMatricesToRotations) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::FeatureLayout layout = motion::feature_layout(m);
  const Eigen::MatrixXd x = motion::encode(m, layout);
  // Average of two frames far apart: the 3x3 blocks are no longer orthonormal.
  Eigen::MatrixXd blend = 0.5 * (x.topRows(10) + x.middleRows(300, 10));
  const motion::Motion d = motion::decode(blend, layout, m);
  for (int f = 0; f < d.frames(); ++f) {
    for (int j = 0; j < d.joints(); ++j) {
      EXPECT_NEAR(d.rotation(f, j).norm(), 1.0, 1e-12);
    }
  }
  // The root integrates from the stored start.
  EXPECT_LT((d.translation(0, 0) - m.translation(0, 0)).norm(), 1e-12);
}

TEST(Features, DecodeRejectsWrongWidth) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::FeatureLayout layout = motion::feature_layout(m);
  EXPECT_THROW(motion::decode(Eigen::MatrixXd::Zero(4, 10), layout, m), std::invalid_argument);
}
