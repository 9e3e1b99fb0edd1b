#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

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
      // Where three.js (OFFSET + channels) and Blender (channels only) could disagree, the OFFSET
      // is zero, so they cannot.
      if (back.skeleton.joints[j].has_position()) {
        EXPECT_EQ(back.skeleton.joints[j].offset, Eigen::Vector3d::Zero());
      }
    }
  }
}

TEST(BvhRoundTrip, FormattingOnThreadsGivesTheSameText) {
  // format_bvh formats its frame lines by chunks of 32 frames side by side: the text must be the
  // sequential one byte for byte, whatever the thread count and however the frames split
  // (one frame, a chunk and one, a long clip with position channels on non-root joints).
  for (const char* clip : {"motion/cmu_cc/002_01.bvh", "motion/cmu_mb/01_01.bvh"}) {
    SCOPED_TRACE(clip);
    if (!std::filesystem::exists(test::shared_data() / clip))
      GTEST_SKIP() << "../shared/data not present";
    const motion::Motion m = io::read_bvh((test::shared_data() / clip).string());
    for (const int frames : {1, 33, m.frames()}) {
      motion::Motion part = m;
      part.resize(frames);
      const std::string one = io::format_bvh(part, 1);
      EXPECT_EQ(io::format_bvh(part, 2), one) << frames << " frames";
      EXPECT_EQ(io::format_bvh(part, 5), one) << frames << " frames";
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
      " JOINT c\n {\n  OFFSET 1 0 0\n  CHANNELS 4 Xposition Zrotation Yrotation Xrotation\n  End "
      "Site\n  {\n   OFFSET 0 2 0\n  }\n }\n}\n"
      "MOTION\nFrames: 2\nFrame Time: 0.1\n10 20 30 1.5 0 0 45\n0 0 0 3 1 2 3\n";
  const motion::Motion m = io::parse_bvh(text, "p.bvh");
  const motion::Motion back = io::parse_bvh(io::format_bvh(m), "w.bvh");
  EXPECT_LT(max_position_error(m, back), 1e-12);
  EXPECT_EQ(back.skeleton.joints[1].channels.size(), 6u);  // animated translation kept
  EXPECT_EQ(back.skeleton.joints[0].channels.size(), 6u);  // the root always gets 6
  // ... with OFFSET 0 0 0 and the whole translation in the channels (1.5 0 0, not 0.5 0 0).
  EXPECT_EQ(back.skeleton.joints[1].offset, Eigen::Vector3d::Zero());
  EXPECT_EQ(back.translation(0, 1), Eigen::Vector3d(1.5, 0, 0));
}

// The root is written with OFFSET 0 0 0 and its world position in the channels, whatever OFFSET
// the source had (Character Creator clips have "OFFSET 0 105.214226 2.1e-05" beside 6 channels).
TEST(BvhRoundTrip, RootOffsetIsZeroAndItsChannelsAbsolute) {
  const char* text =
      "HIERARCHY\nROOT r\n{\n OFFSET 0 105 0\n CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Yrotation Xrotation\n JOINT c\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation "
      "Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 2 0\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.1\n1 100 3 0 0 0 0 0 0\n";
  const motion::Motion m = io::parse_bvh(text, "r.bvh");
  const std::string written = io::format_bvh(m);
  EXPECT_NE(written.find("ROOT r\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition"),
            std::string::npos)
      << written;
  EXPECT_NE(written.find("\n1 100 3 0 0 0 0 0 0\n"), std::string::npos) << written;
  EXPECT_LT(max_position_error(m, io::parse_bvh(written, "w.bvh")), 1e-12);
}

// Position channels equal to the OFFSET within kDropPositionTolerance of the skeleton height (a
// Blender re-export writes every joint's OFFSET again, rounded) are dropped, the OFFSET kept;
// farther, they are kept with OFFSET 0 0 0.
TEST(BvhRoundTrip, PositionChannelsEqualToTheOffsetAreDropped) {
  // Rest extent: 10 (root) + 5 (end site) = 15 along Y.
  auto clip = [](const std::string& frame2) {
    return "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
           "Zrotation Yrotation Xrotation\n JOINT c\n {\n  OFFSET 0 10 0\n  CHANNELS 6 Xposition "
           "Yposition Zposition Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  "
           "}\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0 0 10 0 0 0 30\n0 0 0 0 0 0 " +
           frame2 + " 0 0 30\n";
  };
  const double h = 15.0;
  // 0.9e-5 h off in X: dropped; the joint reads back at its OFFSET.
  const motion::Motion near = io::parse_bvh(clip(std::to_string(0.9e-5 * h) + " 10 0"), "n.bvh");
  ASSERT_DOUBLE_EQ(near.skeleton.rest_extent(), h);
  const std::string near_text = io::format_bvh(near);
  const motion::Motion near_back = io::parse_bvh(near_text, "w.bvh");
  EXPECT_EQ(near_back.skeleton.joints[1].channels.size(), 3u);
  EXPECT_NE(near_text.find("\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Zrotation"), std::string::npos)
      << near_text;
  EXPECT_LE(max_position_error(near, near_back), 1e-5 * h);
  // 1.1e-5 h off: kept, exactly.
  const motion::Motion far = io::parse_bvh(clip(std::to_string(1.1e-5 * h) + " 10 0"), "f.bvh");
  const motion::Motion far_back = io::parse_bvh(io::format_bvh(far), "w.bvh");
  EXPECT_EQ(far_back.skeleton.joints[1].channels.size(), 6u);
  EXPECT_EQ(far_back.skeleton.joints[1].offset, Eigen::Vector3d::Zero());
  EXPECT_LT(max_position_error(far, far_back), 1e-12);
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

// Every Frame Time the reader accepts is written so that it reads back (fuzz finding 8), with the
// same rate to 8 significant digits; rates outside that range are refused rather than written.
TEST(BvhRoundTrip, FrameTimeReadsBackAcrossTheSupportedRange) {
  const std::string head =
      "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\n";
  for (const char* t : {"0.000001", "0.0000012345678", "0.00099", "0.0083333", "0.04", "1", "77.7",
                        "3599.99999", "3600"}) {
    SCOPED_TRACE(t);
    const motion::Motion m = io::parse_bvh(head + "Frame Time: " + t + "\n45\n", "t.bvh");
    const std::string text = io::format_bvh(m);
    const motion::Motion back = io::parse_bvh(text, "w.bvh");
    EXPECT_NEAR(back.fps, m.fps, 5e-8 * m.fps);
  }
  const motion::Motion m = io::parse_bvh(head + "Frame Time: 0.000001\n45\n", "t.bvh");
  EXPECT_EQ(m.fps, 1e6);
  EXPECT_NE(io::format_bvh(m).find("\nFrame Time: 0.0000010000000\n"), std::string::npos);
  motion::Motion bad = m;
  for (double fps : {1.1e6, 1.0 / 3601.0, 0.0, -30.0, std::nan("")}) {
    SCOPED_TRACE(fps);
    bad.fps = fps;
    EXPECT_THROW(io::format_bvh(bad), std::invalid_argument);
  }
}
