#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/up_axis.hpp"
#include "test_data.hpp"

using namespace mamm;

TEST(Features, LayoutAndScaleFollowAlgorithmDoc) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::FeatureLayout layout = motion::feature_layout(m);
  // 31 joints, all with rotation channels: 4 + 9 * 31 channels; CMU files are Y-up.
  EXPECT_EQ(layout.channels(), 4 + 9 * 31);
  EXPECT_EQ(layout.up.axis, 1);
  EXPECT_TRUE(layout.up.positive);
  // Largest CMU offset is 7.03959 (LeftLeg -> LeftFoot) ... ceil -> 8.
  EXPECT_DOUBLE_EQ(layout.position_scale, 1.0 / std::ceil(m.skeleton.max_offset_length()));
  const Eigen::MatrixXd x = motion::encode(m, layout);
  ASSERT_EQ(x.rows(), m.frames());
  const double s = layout.position_scale;
  // Height absolute; frame 0 repeats frame 1's displacement and turn.
  EXPECT_DOUBLE_EQ(x(9, 0), s * m.translation(9, 0).y());
  EXPECT_EQ(x.row(0).segment<3>(1), x.row(1).segment<3>(1));
  // The ground displacement has the length of the root's ground-plane step, whatever the heading.
  const Eigen::Vector3d d = m.translation(5, 0) - m.translation(4, 0);
  EXPECT_NEAR(x.row(5).segment<2>(1).norm(), s * std::hypot(d.x(), d.z()), 1e-12);
  // The heading change is the change of the root's twist about Y, times 30.
  EXPECT_NE(layout.forward_axis, 1);  // a horizontal body axis of the root (X or Z for CMU)
  const int fa = layout.forward_axis;
  const double h4 = motion::heading_of(m.rotation(4, 0), layout.up, fa),
               h5 = motion::heading_of(m.rotation(5, 0), layout.up, fa);
  EXPECT_NEAR(x(5, 3), 30.0 * (h5 - h4), 1e-9);
  // Each 3x3 block is a rotation matrix, row-major: other joints' local rotations as they are.
  Eigen::Matrix3d r;
  for (int a = 0; a < 3; ++a) r.row(a) = x.block<1, 3>(7, motion::FeatureLayout::block(4) + 3 * a);
  EXPECT_LT((r - m.rotation(7, 4).toRotationMatrix()).norm(), 1e-12);
  // The root's block has no heading left.
  for (int a = 0; a < 3; ++a) r.row(a) = x.block<1, 3>(7, motion::FeatureLayout::block(0) + 3 * a);
  EXPECT_NEAR(motion::heading_of(Eigen::Quaterniond(r), layout.up, layout.forward_axis), 0.0, 1e-9);
}

// The old convention (world-frame root displacement, global root rotation) made a walk north and
// the same walk turned to face south different patches; now they are the same features, so the
// aligner can blend them without a flip.
TEST(Features, TurningTheWholeClipChangesNothingButTheStart) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  motion::Motion turned = m;
  const Eigen::Quaterniond half(Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitY()));
  for (int f = 0; f < m.frames(); ++f) {
    turned.translations.block<1, 3>(f, 0) = (half * m.translation(f, 0)).transpose();
    turned.rotation(f, 0) = half * m.rotation(f, 0);
  }
  const Eigen::MatrixXd a = motion::encode(m, motion::feature_layout(m));
  const Eigen::MatrixXd b = motion::encode(turned, motion::feature_layout(turned));
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9);
}

// A Z-up file (as Blender exports) gives the same features as the same motion Y-up.
TEST(Features, ZUpIsReadAsUp) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  motion::Motion z = m;
  // Y-up to Z-up: (x, y, z) -> (x, -z, y), a rotation of +90 degrees about X.
  const Eigen::Quaterniond to_z(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()));
  for (int f = 0; f < m.frames(); ++f) {
    z.translations.block<1, 3>(f, 0) = (to_z * m.translation(f, 0)).transpose();
    z.rotation(f, 0) = to_z * m.rotation(f, 0);
  }
  const motion::FeatureLayout lz = motion::feature_layout(z);
  EXPECT_EQ(lz.up.axis, 2);
  const motion::Motion back = motion::decode(motion::encode(z, lz), lz, z);
  EXPECT_LT(
      (motion::forward_kinematics(back) - motion::forward_kinematics(z)).cwiseAbs().maxCoeff() /
          z.skeleton.rest_extent(),
      1e-6);
  const Eigen::MatrixXd a = motion::encode(m, motion::feature_layout(m));
  const Eigen::MatrixXd b = motion::encode(z, lz);
  // Height, step, turn and every joint below the root are the same (the root's tilt differs by the
  // fixed turn that made the file Z-up).
  EXPECT_LT((a.leftCols(4) - b.leftCols(4)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.rightCols(a.cols() - 13) - b.rightCols(b.cols() - 13)).cwiseAbs().maxCoeff(), 1e-9);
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

// Every shared clip is a Y-up file of a standing or moving person: the guess must say +Y, the
// Character Creator clip with raised arms (001_14) included; the same clips turned Z-up say +Z.
TEST(Features, GuessesUpOnEveryClip) {
  const auto files = test::shared_bvh_files();
  if (files.empty()) GTEST_SKIP() << "../shared/data not present";
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const motion::Motion m = io::read_bvh(path.string());
    const motion::UpAxis up = motion::guess_up_axis(m);
    EXPECT_EQ(up.axis, 1);
    EXPECT_TRUE(up.positive);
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
  // The root's ground-plane position integrates from the stored start; its height is as blended.
  EXPECT_NEAR(d.translation(0, 0).x(), m.translation(0, 0).x(), 1e-12);
  EXPECT_NEAR(d.translation(0, 0).z(), m.translation(0, 0).z(), 1e-12);
  EXPECT_NEAR(d.translation(0, 0).y(), 0.5 * (m.translation(0, 0).y() + m.translation(300, 0).y()),
              1e-9);
  // The blend check reports how far apart the blended rotations were; exact rotations give 0.
  motion::DecodeReport rep;
  (void)motion::decode(blend, layout, m, &rep);
  EXPECT_GT(rep.worst_blend_degrees, 1.0);
  EXPECT_LT(rep.worst_blend_degrees, 180.0);
  (void)motion::decode(x, layout, m, &rep);
  EXPECT_LT(rep.worst_blend_degrees, 1e-3);
}

TEST(Features, DecodeRejectsWrongWidth) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::FeatureLayout layout = motion::feature_layout(m);
  EXPECT_THROW(motion::decode(Eigen::MatrixXd::Zero(4, 10), layout, m), std::invalid_argument);
}

TEST(Features, DecodeGivesTheSameBitsOnAnyThreadCount) {
  // A blend (two frames' features averaged, as a plan does) of the bundled clip's frames: the
  // rotations, the root path and the blend check are the same bits on 1, 2 and 3 threads.
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const motion::FeatureLayout layout = motion::feature_layout(m);
  const Eigen::MatrixXd X = motion::encode(m, layout);
  const Eigen::Index n = X.rows() - 27;  // frames 20.. with frames 27.. (past the leading T-pose)
  const Eigen::MatrixXd blend = 0.5 * (X.middleRows(20, n) + X.bottomRows(n));
  motion::DecodeReport one, many;
  const motion::Motion a = motion::decode(blend, layout, m, &one, 1);
  for (const int threads : {2, 3}) {
    const motion::Motion b = motion::decode(blend, layout, m, &many, threads);
    ASSERT_EQ(a.translations, b.translations);
    for (size_t i = 0; i < a.rotations.size(); ++i)
      ASSERT_EQ(a.rotations[i].coeffs(), b.rotations[i].coeffs()) << i;
    EXPECT_EQ(one.worst_blend_degrees, many.worst_blend_degrees);
    EXPECT_EQ(one.worst_frame, many.worst_frame);
    EXPECT_EQ(one.worst_joint, many.worst_joint);
  }
  EXPECT_GT(one.worst_blend_degrees, 1.0);  // a real blend, not a copy
  EXPECT_GE(one.worst_frame, 64);           // ... whose worst lies past the first chunk
}
