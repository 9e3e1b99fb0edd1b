#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/rotation.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {

// Two joints with different rotation orders, position channels on a non-root joint, a name with
// spaces, colons and dots, tabs, an End Site, and a joint with no channels.
const char* kMixed =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT mixamorig:Left Up.Leg\n"
    "\t{\n"
    "\t\tOFFSET 1 -2 0\n"
    "\t\tCHANNELS 3 Xrotation Yrotation Zrotation\n"
    "\t\tJOINT Knee\n"
    "\t\t{\n"
    "\t\t  OFFSET 0 -3 0\n"
    "\t\t  CHANNELS 4 Yposition Zrotation Xposition Yrotation\n"
    "\t\t  End Site\n"
    "\t\t  {\n"
    "\t\t    OFFSET 0 -1 0.5\n"
    "\t\t  }\n"
    "\t\t}\n"
    "\t}\n"
    "\tJOINT Fixed\n"
    "\t{\n"
    "\t\tOFFSET 0 4 0\n"
    "\t\tCHANNELS 0\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.04\n"
    "1 2 3 10 20 30 5 6 7 -2.5 45 0.75 -10\n"
    "0 0 0 0 0 0 0 0 0 -3 0 0 0\n";

std::string with_line_endings(std::string s, const std::string& ending) {
  std::string out;
  for (char c : s) {
    if (c == '\n') {
      out += ending;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

TEST(BvhRead, ChannelsDriveTheLayout) {
  const motion::Motion m = io::parse_bvh(kMixed, "mixed.bvh");
  ASSERT_EQ(m.joints(), 4);
  EXPECT_EQ(m.skeleton.joints[1].name, "mixamorig:Left Up.Leg");
  EXPECT_EQ(m.skeleton.joints[2].parent, 1);
  EXPECT_EQ(m.skeleton.joints[3].parent, 0);
  EXPECT_TRUE(m.skeleton.joints[2].end_site.has_value());
  EXPECT_EQ(*m.skeleton.joints[2].end_site, Eigen::Vector3d(0, -1, 0.5));
  EXPECT_EQ(m.skeleton.channel_count(), 13);
  EXPECT_EQ(m.frames(), 2);
  EXPECT_DOUBLE_EQ(m.fps, 25.0);
  // Root: position channels, then Z X Y rotation, intrinsic.
  EXPECT_EQ(m.translation(0, 0), Eigen::Vector3d(1, 2, 3));
  const std::array<int, 3> zxy = {2, 0, 1};
  const std::array<double, 3> root_deg = {10, 20, 30};
  EXPECT_LT(m.rotation(0, 0).angularDistance(motion::euler_to_quaternion(zxy, root_deg)), 1e-12);
  // Knee: Yposition -2.5 replaces OFFSET y, Xposition 0.75 replaces OFFSET x, z stays the OFFSET's.
  EXPECT_EQ(m.translation(0, 2), Eigen::Vector3d(0.75, -2.5, 0));
  const std::array<int, 2> zy = {2, 1};
  const std::array<double, 2> knee_deg = {45, -10};
  EXPECT_LT(m.rotation(0, 2).angularDistance(motion::euler_to_quaternion(zy, knee_deg)), 1e-12);
  // A joint without channels keeps its OFFSET and the identity.
  EXPECT_EQ(m.translation(1, 3), Eigen::Vector3d(0, 4, 0));
  EXPECT_LT(m.rotation(1, 3).angularDistance(Eigen::Quaterniond::Identity()), 1e-15);
}

TEST(BvhRead, LineEndingsAndBracesOnTheSameLine) {
  const motion::Motion lf = io::parse_bvh(kMixed, "lf.bvh");
  const Eigen::MatrixXd ref = motion::forward_kinematics(lf);
  for (const std::string ending : {"\r\n", "\r"}) {
    const motion::Motion m = io::parse_bvh(with_line_endings(kMixed, ending), "x.bvh");
    EXPECT_EQ(motion::forward_kinematics(m), ref);
  }
  std::string same_line = kMixed;
  same_line.replace(same_line.find("ROOT Hips\n{"), 11, "ROOT Hips {");
  EXPECT_EQ(motion::forward_kinematics(io::parse_bvh(same_line, "y.bvh")), ref);
}

TEST(BvhRead, ForwardKinematicsOfAKnownPose) {
  // Root at (1,2,3) rotated 90° about Z: the child at OFFSET (1,0,0) lands at (1,3,3).
  const char* text =
      "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
      "Yrotation Xrotation\n"
      " JOINT c\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {\n "
      "  OFFSET 0 2 0\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.0333333\n1 2 3 90 0 0 0 0 90\n";
  const motion::Motion m = io::parse_bvh(text, "k.bvh");
  EXPECT_EQ(m.fps, 30.0);
  const Eigen::MatrixXd p = motion::forward_kinematics(m);
  EXPECT_LT((p.row(0).segment<3>(3) - Eigen::RowVector3d(1, 3, 3)).norm(), 1e-12);
  // End site: child rotated by Rz(90)·Rx(90); (0,2,0) -> Rx: (0,0,2) -> Rz: (0,0,2); plus (1,3,3).
  const Eigen::MatrixXd e = motion::end_site_positions(m);
  EXPECT_LT((e.row(0) - Eigen::RowVector3d(1, 3, 5)).norm(), 1e-12);
}

TEST(BvhRead, EveryBundledAndSharedFileParses) {
  std::vector<std::filesystem::path> files = test::shared_bvh_files();
  files.push_back(test::repo_data() / "cmu_01_01_30fps.bvh");
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const motion::Motion m = io::read_bvh(path.string());
    EXPECT_GT(m.frames(), 0);
    EXPECT_GT(m.joints(), 1);
    EXPECT_TRUE(m.skeleton.validate().empty());
  }
}

TEST(BvhRead, CgspeedFileMixesRotationOrders) {
  const auto path = test::shared_data() / "motion/cmu_mb/131_01.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP();
  const motion::Motion m = io::read_bvh(path.string());
  std::set<std::vector<int>> orders;
  for (const auto& j : m.skeleton.joints) orders.insert(j.rotation_axes());
  EXPECT_GE(orders.size(), 2u);
}

// A real file with one frame line more than its header declares (Debian's assimp-testmodels,
// installed by scripts/install-deps.sh): Blender and three.js load it, so do we, with a warning.
TEST(BvhRead, AssimpBoxingToesReadsTheDeclaredFramesWithAWarning) {
  const std::string path = "/usr/share/assimp/models/BVH/Boxing_Toes.bvh";
  if (!std::filesystem::exists(path))
    GTEST_SKIP() << path << " is missing: apt-get install assimp-testmodels";
  std::vector<std::string> warnings;
  const motion::Motion m = io::read_bvh(path, {}, &warnings);
  EXPECT_EQ(m.frames(), 3069);
  EXPECT_DOUBLE_EQ(m.fps, 100.0);
  EXPECT_EQ(warnings,
            std::vector<std::string>{
                path + ":3199: 1 more frame line than 'Frames: 3069' declares, from this line "
                       "on; read the first 3069 frames, as three.js' BVHLoader does"});
}
