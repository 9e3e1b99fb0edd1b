#include <gtest/gtest.h>

#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/resample.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {
double max_position_error(const motion::Motion& a, const motion::Motion& b) {
  const Eigen::MatrixXd pa = motion::forward_kinematics(a);
  const Eigen::MatrixXd pb = motion::forward_kinematics(b);
  EXPECT_EQ(pa.rows(), pb.rows());
  EXPECT_EQ(pa.cols(), pb.cols());
  if (pa.rows() != pb.rows() || pa.cols() != pb.cols()) return 1e300;
  double e = (pa - pb).cwiseAbs().maxCoeff();
  const Eigen::MatrixXd ea = motion::end_site_positions(a);
  const Eigen::MatrixXd eb = motion::end_site_positions(b);
  if (ea.size() > 0) e = std::max(e, (ea - eb).cwiseAbs().maxCoeff());
  return e;
}
}  // namespace

TEST(BvhRoundTrip, EverySharedFileReproducesJointPositions) {
  std::vector<std::filesystem::path> files = test::shared_bvh_files();
  files.push_back(test::repo_data() / "cmu_01_01_30fps.bvh");
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const motion::Motion m = io::read_bvh(path.string());
    const motion::Motion back = io::parse_bvh(io::format_bvh(m), "written.bvh");
    EXPECT_EQ(back.skeleton.size(), m.skeleton.size());
    EXPECT_DOUBLE_EQ(back.fps, m.fps);
    EXPECT_LT(max_position_error(m, back) / m.skeleton.rest_extent(), 1e-4);
    for (int j = 0; j < m.joints(); ++j) {
      EXPECT_EQ(back.skeleton.joints[j].name, m.skeleton.joints[j].name);
      EXPECT_EQ(back.skeleton.joints[j].parent, m.skeleton.joints[j].parent);
    }
  }
}

TEST(BvhRoundTrip, WrittenFileUsesTheSafeSubset) {
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const std::string text = io::format_bvh(m);
  const motion::Motion back = io::parse_bvh(text, "w.bvh");
  EXPECT_EQ(back.skeleton.joints[0].channels.size(), 6u);
  for (int j = 1; j < back.joints(); ++j) {
    ASSERT_EQ(back.skeleton.joints[j].channels.size(), 3u);
    // Each joint keeps its original rotation order.
    EXPECT_EQ(back.skeleton.joints[j].rotation_axes(), m.skeleton.joints[j].rotation_axes());
  }
  EXPECT_NE(text.find("Frame Time: 0.0333333333\n"), std::string::npos);
}

TEST(BvhRoundTrip, NonRootPositionChannelsAreKept) {
  const char* text =
      "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
      " JOINT c\n {\n  OFFSET 1 0 0\n  CHANNELS 4 Xposition Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 2 0\n  }\n }\n}\n"
      "MOTION\nFrames: 2\nFrame Time: 0.1\n10 20 30 1.5 0 0 45\n0 0 0 3 1 2 3\n";
  const motion::Motion m = io::parse_bvh(text, "p.bvh");
  const motion::Motion back = io::parse_bvh(io::format_bvh(m), "w.bvh");
  EXPECT_LT(max_position_error(m, back), 1e-12);
  EXPECT_EQ(back.skeleton.joints[1].channels.size(), 6u);  // animated translation kept
  EXPECT_EQ(back.skeleton.joints[0].channels.size(), 6u);  // the root always gets 6
}

TEST(BvhRoundTrip, ResampledWriteKeepsTheSkeleton) {
  const auto path = test::shared_data() / "motion/cmu_cc/002_01.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP();
  const motion::Motion m = motion::resample(io::read_bvh(path.string()), 30.0);
  const motion::Motion back = io::parse_bvh(io::format_bvh(m), "w.bvh");
  EXPECT_EQ(back.frames(), m.frames());
  EXPECT_DOUBLE_EQ(back.fps, 30.0);
  EXPECT_LT(max_position_error(m, back) / m.skeleton.rest_extent(), 1e-4);
}
