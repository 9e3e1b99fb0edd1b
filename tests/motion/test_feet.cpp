#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {

struct Found {
  motion::Motion motion;
  Eigen::MatrixXd fk;
  motion::UpAxis up;
  motion::Feet feet;
};

Found load(const std::filesystem::path& path) {
  Found r;
  r.motion = io::read_bvh(path.string());
  r.fk = motion::forward_kinematics(r.motion);
  r.up = motion::guess_up_axis(r.motion.skeleton, r.fk);
  r.feet = motion::find_feet(r.motion.skeleton, r.up);
  return r;
}

// "hip/knee/ankle/toe" names of a leg ("-" for no toe).
std::string names(const motion::Skeleton& s, const motion::Leg& leg) {
  auto name = [&](int j) { return j >= 0 ? s.joints[j].name : std::string("-"); };
  return name(leg.hip) + "/" + name(leg.knee) + "/" + name(leg.ankle) + "/" + name(leg.toe);
}

// The repository's CMU skeleton with its joints renamed (names not in `rename` keep their own).
motion::Skeleton renamed(const std::map<std::string, std::string>& rename) {
  motion::Skeleton s = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string()).skeleton;
  for (motion::Joint& j : s.joints) {
    const auto it = rename.find(j.name);
    if (it != rename.end()) j.name = it->second;
  }
  return s;
}

const motion::UpAxis kYUp{1, true};

}  // namespace

TEST(Feet, FindsBothLegsOfTheBundledCmuClipByName) {
  const Found r = load(test::repo_data() / "cmu_01_01_30fps.bvh");
  ASSERT_EQ(r.feet.legs.size(), 2u) << r.feet.how;
  EXPECT_EQ(r.feet.how, "names (CMU/cgspeed)");
  EXPECT_EQ(r.feet.legs[0].side, "left");
  EXPECT_EQ(r.feet.legs[1].side, "right");
  EXPECT_EQ(names(r.motion.skeleton, r.feet.legs[0]), "LeftUpLeg/LeftLeg/LeftFoot/LeftToeBase");
  EXPECT_EQ(names(r.motion.skeleton, r.feet.legs[1]), "RightUpLeg/RightLeg/RightFoot/RightToeBase");
  // Contact joints: ankle then toe, leg by leg.
  const std::vector<int> c = r.feet.contact_joints();
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(r.motion.skeleton.joints[c[0]].name, "LeftFoot");
  EXPECT_EQ(r.motion.skeleton.joints[c[1]].name, "LeftToeBase");
  EXPECT_EQ(r.motion.skeleton.joints[c[2]].name, "RightFoot");
  EXPECT_EQ(r.motion.skeleton.joints[c[3]].name, "RightToeBase");
}

TEST(Feet, FindsTheLegsOfEverySkeletonFamilyByName) {
  struct Case {
    const char* file;
    const char* how;
    const char* left;
    const char* right;
  };
  const Case cases[] = {
      {"cmu_mb/01_01.bvh", "names (CMU/cgspeed)", "LeftUpLeg/LeftLeg/LeftFoot/LeftToeBase",
       "RightUpLeg/RightLeg/RightFoot/RightToeBase"},
      {"derived_30fps/131_01_30fps.bvh", "names (LeftHip/LeftKnee/LeftAnkle/LeftToe)",
       "LeftHip/LeftKnee/LeftAnkle/LeftToe", "RightHip/RightKnee/RightAnkle/RightToe"},
      // Twist and share bones (CC_Base_L_ThighTwist01, CC_Base_L_ToeBaseShareBone, ...) skipped.
      {"cmu_cc/001_01.bvh", "names (Character Creator)",
       "CC_Base_L_Thigh/CC_Base_L_Calf/CC_Base_L_Foot/CC_Base_L_ToeBase",
       "CC_Base_R_Thigh/CC_Base_R_Calf/CC_Base_R_Foot/CC_Base_R_ToeBase"},
      {"cmu_cc_library/005_01.bvh", "names (Character Creator)",
       "CC_Base_L_Thigh/CC_Base_L_Calf/CC_Base_L_Foot/CC_Base_L_ToeBase",
       "CC_Base_R_Thigh/CC_Base_R_Calf/CC_Base_R_Foot/CC_Base_R_ToeBase"},
      // lButtock sits above lThigh; the feet have no toe joint.
      {"cmu_sl/60_10_scaled.bvh", "names (SecondLife/Poser)", "lThigh/lShin/lFoot/-",
       "rThigh/rShin/rFoot/-"},
  };
  for (const Case& c : cases) {
    const auto path = test::shared_data() / "motion" / c.file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "../shared/data not present";
    SCOPED_TRACE(c.file);
    const Found r = load(path);
    ASSERT_EQ(r.feet.legs.size(), 2u) << r.feet.how;
    EXPECT_EQ(r.feet.how, c.how);
    EXPECT_EQ(names(r.motion.skeleton, r.feet.legs[0]), c.left);
    EXPECT_EQ(names(r.motion.skeleton, r.feet.legs[1]), c.right);
  }
}

TEST(Feet, EveryClipHasALeftAndARightLeg) {
  auto files = test::shared_bvh_files();
  for (const char* f : {"cmu_01_01_30fps.bvh", "cmu_01_03_30fps_12s.bvh"}) {
    files.push_back(test::repo_data() / f);
  }
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const Found r = load(path);
    ASSERT_EQ(r.feet.legs.size(), 2u) << r.feet.how;
    EXPECT_EQ(r.feet.legs[0].side, "left");
    EXPECT_EQ(r.feet.legs[1].side, "right");
    const motion::Skeleton& s = r.motion.skeleton;
    for (const motion::Leg& leg : r.feet.legs) {
      // A chain hip -> knee -> ankle (-> toe) whose two bones are long ones (thigh and shin).
      auto below = [&](int ancestor, int j) {
        for (int p = s.joints[j].parent; p >= 0; p = s.joints[p].parent) {
          if (p == ancestor) return true;
        }
        return false;
      };
      EXPECT_TRUE(below(leg.hip, leg.knee));
      EXPECT_TRUE(below(leg.knee, leg.ankle));
      if (leg.toe >= 0) {
        EXPECT_TRUE(below(leg.ankle, leg.toe));
      }
      auto bone = [&](int a, int b) {
        return (r.fk.block<1, 3>(0, 3 * a) - r.fk.block<1, 3>(0, 3 * b)).norm();
      };
      EXPECT_GT(bone(leg.hip, leg.knee), 0.15 * s.rest_extent());
      EXPECT_GT(bone(leg.knee, leg.ankle), 0.15 * s.rest_extent());
    }
  }
}

TEST(Feet, FindsBlenderMixamoAndOtherNamings) {
  struct Scheme {
    const char* how;
    std::vector<std::string> left;  // hip, knee, ankle, toe
    std::vector<std::string> right;
  };
  const Scheme schemes[] = {
      {"names (Mixamo)",
       {"mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot", "mixamorig:LeftToeBase"},
       {"mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot",
        "mixamorig:RightToeBase"}},
      {"names (Blender)",
       {"thigh.L", "shin.L", "foot.L", "toe.L"},
       {"thigh.R", "shin.R", "foot.R", "toe.R"}},
      {"names (LeftThigh/LeftShin/LeftFoot/LeftToe)",
       {"LeftThigh", "LeftShin", "LeftFoot", "LeftToe"},
       {"RightThigh", "RightShin", "RightFoot", "RightToe"}},
      {"names (l_hip/l_knee/l_ankle/l_ball)",
       {"l_hip", "l_knee", "l_ankle", "l_ball"},
       {"r_hip", "r_knee", "r_ankle", "r_ball"}},
      {"names (3ds Max Biped)",
       {"Bip01 L Thigh", "Bip01 L Calf", "Bip01 L Foot", "Bip01 L Toe0"},
       {"Bip01 R Thigh", "Bip01 R Calf", "Bip01 R Foot", "Bip01 R Toe0"}},
  };
  const char* cmu_left[] = {"LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"};
  const char* cmu_right[] = {"RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"};
  for (const Scheme& s : schemes) {
    SCOPED_TRACE(s.how);
    std::map<std::string, std::string> rename;
    for (int i = 0; i < 4; ++i) {
      rename[cmu_left[i]] = s.left[static_cast<size_t>(i)];
      rename[cmu_right[i]] = s.right[static_cast<size_t>(i)];
    }
    const motion::Skeleton skel = renamed(rename);
    const motion::Feet feet = motion::find_feet(skel, kYUp);
    ASSERT_EQ(feet.legs.size(), 2u) << feet.how;
    EXPECT_EQ(feet.how, s.how);
    EXPECT_EQ(names(skel, feet.legs[0]),
              s.left[0] + "/" + s.left[1] + "/" + s.left[2] + "/" + s.left[3]);
    EXPECT_EQ(names(skel, feet.legs[1]),
              s.right[0] + "/" + s.right[1] + "/" + s.right[2] + "/" + s.right[3]);
  }
}

TEST(Feet, TwistAndEndBonesAreNotLegJoints) {
  // A twist bone between the thigh and the knee (as Character Creator has), a roll bone named like
  // a thigh above it, and a toe "end" bone: none of them is taken for a leg joint.
  motion::Skeleton skel =
      renamed({{"LHipJoint", "LeftUpLeg_Roll"}, {"LeftToeBase", "LeftToe_End"}});
  const int thigh = skel.find("LeftUpLeg");
  motion::Joint twist;
  twist.name = "LeftUpLegTwist";
  twist.parent = thigh;
  skel.joints.insert(skel.joints.begin() + thigh + 1, twist);
  for (size_t j = static_cast<size_t>(thigh) + 2; j < skel.joints.size(); ++j) {
    if (skel.joints[j].parent > thigh) ++skel.joints[j].parent;
  }
  skel.joints[static_cast<size_t>(skel.find("LeftLeg"))].parent = thigh + 1;
  ASSERT_EQ(skel.validate(), "");
  const motion::Feet feet = motion::find_feet(skel, kYUp);
  ASSERT_EQ(feet.legs.size(), 2u) << feet.how;
  EXPECT_EQ(names(skel, feet.legs[0]), "LeftUpLeg/LeftLeg/LeftFoot/-");
  EXPECT_EQ(names(skel, feet.legs[1]), "RightUpLeg/RightLeg/RightFoot/RightToeBase");
}

TEST(Feet, TopologyFindsTheLegsWhenNamesSayNothing) {
  motion::Skeleton skel = renamed({});
  std::vector<std::string> original;
  for (motion::Joint& j : skel.joints) {
    original.push_back(j.name);
    j.name = "joint" + std::to_string(original.size());
  }
  const motion::Feet feet = motion::find_feet(skel, kYUp);
  ASSERT_EQ(feet.legs.size(), 2u) << feet.how;
  EXPECT_EQ(feet.how, "topology");
  // Skipping the short pelvis-to-hip bone (LHipJoint): the two long bones are thigh and shin.
  auto orig = [&](const motion::Leg& l) {
    return original[static_cast<size_t>(l.hip)] + "/" + original[static_cast<size_t>(l.knee)] +
           "/" + original[static_cast<size_t>(l.ankle)] + "/" +
           original[static_cast<size_t>(l.toe)];
  };
  EXPECT_EQ(orig(feet.legs[0]), "LeftUpLeg/LeftLeg/LeftFoot/LeftToeBase");
  EXPECT_EQ(orig(feet.legs[1]), "RightUpLeg/RightLeg/RightFoot/RightToeBase");
  EXPECT_EQ(feet.legs[0].side, "leg 1");
  EXPECT_EQ(feet.legs[1].side, "leg 2");
  // Upside down (up = -Y) only the neck leaves a joint "downwards": no legs, and `how` says why.
  const motion::Feet none = motion::find_feet(skel, motion::UpAxis{1, false});
  EXPECT_FALSE(none.found());
  EXPECT_EQ(none.how.rfind("no legs", 0), 0u) << none.how;
}

TEST(Feet, AChainWithoutLegsHasNoFeet) {
  motion::Skeleton skel;
  for (int i = 0; i < 3; ++i) {
    motion::Joint j;
    j.name = "bone" + std::to_string(i);
    j.parent = i - 1;
    j.offset = Eigen::Vector3d(0.0, i == 0 ? 0.0 : -1.0, 0.0);
    skel.joints.push_back(j);
  }
  const motion::Feet feet = motion::find_feet(skel, kYUp);
  EXPECT_FALSE(feet.found());
  EXPECT_TRUE(feet.contact_joints().empty());
  EXPECT_EQ(feet.how.rfind("no legs", 0), 0u) << feet.how;
  EXPECT_FALSE(motion::find_feet(motion::Skeleton{}, kYUp).found());
}

namespace {

// A two-legged clip's contacts (columns: left ankle, left toe, right ankle, right toe) and its
// floor.
struct Planted {
  Found r;
  double floor = 0.0;
  Eigen::MatrixXd c;
};

Planted planted(const std::filesystem::path& path) {
  Planted p;
  p.r = load(path);
  EXPECT_EQ(p.r.feet.legs.size(), 2u);
  p.floor = motion::floor_height(p.r.fk, p.r.feet, p.r.up);
  p.c = motion::detect_contacts(p.r.motion, p.r.fk, p.r.feet, p.r.up, p.floor);
  EXPECT_EQ(p.c.rows(), p.r.motion.frames());
  EXPECT_EQ(p.c.cols(), 4);
  return p;
}

// The frames with only one foot planted, as a run-length string: L R L R ...
std::string steps_of(const Eigen::MatrixXd& c) {
  std::string steps;
  for (int f = 0; f < c.rows(); ++f) {
    const bool left = c.row(f).head<2>().maxCoeff() > 0.5;
    const bool right = c.row(f).tail<2>().maxCoeff() > 0.5;
    const char s = left && !right ? 'L' : right && !left ? 'R' : 0;
    if (s && (steps.empty() || steps.back() != s)) steps.push_back(s);
  }
  return steps;
}

}  // namespace

TEST(Feet, ContactsOnAWalkAlternateLeftAndRight) {
  for (const char* file : {"derived_30fps/002_01_30fps.bvh", "cmu_cc/002_01.bvh"}) {
    const auto path = test::shared_data() / "motion" / file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "../shared/data not present";
    SCOPED_TRACE(file);
    const Planted p = planted(path);
    const Eigen::MatrixXd& c = p.c;
    ASSERT_EQ(c.cols(), 4);
    const std::string steps = steps_of(c);
    int left_frames = 0, right_frames = 0, some_frames = 0;
    for (int f = 0; f < c.rows(); ++f) {
      const bool left = c.row(f).head<2>().maxCoeff() > 0.5;
      const bool right = c.row(f).tail<2>().maxCoeff() > 0.5;
      left_frames += left;
      right_frames += right;
      some_frames += left || right;
    }
    // The walk's ~3 s (86 frames at 30 fps) hold about three steps per foot.
    EXPECT_GE(steps.size(), 5u) << steps;
    const double n = static_cast<double>(c.rows());
    EXPECT_GT(left_frames / n, 0.25);
    EXPECT_LT(left_frames / n, 0.75);
    EXPECT_GT(right_frames / n, 0.25);
    EXPECT_LT(right_frames / n, 0.75);
    EXPECT_GT(some_frames / n, 0.7);
  }
}

TEST(Feet, ContactsOnARunWhosePlantedFeetStandAboveItsFloorAreFoundAtTheirStanceHeight) {
  // CMU 02_03 (run/jog, Character Creator): the toes dip to the floor (their 2nd percentile) in
  // the swing, and each planted foot stands 3-6 % of the skeleton height above it, so no still
  // frame lies in the 3 % band (the band alone found 2 frames, on one toe, and the foot lock
  // held nothing: foot skate 1.9x the original's on a 12 s sine).
  for (const char* file : {"cmu_cc/002_03.bvh", "derived_30fps/002_03_30fps.bvh"}) {
    const auto path = test::shared_data() / "motion" / file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "../shared/data not present";
    SCOPED_TRACE(file);
    const Planted p = planted(path);
    const Found& r = p.r;
    const Eigen::MatrixXd& c = p.c;
    ASSERT_EQ(c.cols(), 4);
    const double floor = p.floor, extent = r.motion.skeleton.rest_extent();
    const std::vector<int> joints = r.feet.contact_joints();
    // Each leg plants (on its toe: the ankles of a run are hardly ever still), the frames
    // alternate between the legs, and every contact is still and low on the body.
    for (int leg = 0; leg < 2; ++leg) EXPECT_GE(c.col(2 * leg + 1).sum(), 4.0) << "leg " << leg;
    for (int f = 0; f < c.rows(); ++f) {
      for (int k = 0; k < 4; ++k) {
        if (c(f, k) < 0.5) continue;
        const int j = joints[static_cast<size_t>(k)];
        EXPECT_LT(r.fk(f, 3 * j + 1) - floor, 0.13 * extent) << "frame " << f << " joint " << k;
        const std::vector<double> v = motion::ground_speeds(r.fk, j, r.up, r.motion.fps);
        EXPECT_LT(v[static_cast<size_t>(f)], 0.15 * extent) << "frame " << f << " joint " << k;
      }
    }
    EXPECT_GE(steps_of(c).size(), 3u) << steps_of(c);  // 1.4 s of running: three footfalls
  }
  // A walk whose feet do reach the band is read as before: the band alone.
  const Planted w = planted(test::repo_data() / "cmu_01_01_30fps.bvh");
  const double floor = w.floor, extent = w.r.motion.skeleton.rest_extent();
  const Eigen::MatrixXd& c = w.c;
  const std::vector<int> joints = w.r.feet.contact_joints();
  for (int f = 0; f < c.rows(); ++f) {
    for (int k = 0; k < c.cols(); ++k) {
      if (c(f, k) > 0.5) {
        ASSERT_LE(w.r.fk(f, 3 * joints[static_cast<size_t>(k)] + 1), floor + 0.03 * extent + 1e-9);
      }
    }
  }
}

TEST(Feet, ContactsOnTheJumpingClipPlantBothFeetAndLeaveTheFlights) {
  const Found r = load(test::repo_data() / "cmu_01_01_30fps.bvh");
  const double floor = motion::floor_height(r.fk, r.feet, r.up);
  const double extent = r.motion.skeleton.rest_extent();
  const Eigen::MatrixXd c = motion::detect_contacts(r.motion, r.fk, r.feet, r.up, floor);
  // The floor lies under the standing feet: the toes rest at it.
  const int toe = r.feet.legs[0].toe;
  EXPECT_NEAR(r.fk(0, 3 * toe + 1), floor, 0.03 * extent);
  int both = 0, flight = 0, airborne_contacts = 0;
  for (int f = 0; f < c.rows(); ++f) {
    const bool left = c.row(f).head<2>().maxCoeff() > 0.5;
    const bool right = c.row(f).tail<2>().maxCoeff() > 0.5;
    both += left && right;
    // Every contact joint higher than 10 % of the skeleton above the floor: in the air.
    bool airborne = true;
    for (int j : r.feet.contact_joints()) airborne &= r.fk(f, 3 * j + 1) > floor + 0.1 * extent;
    flight += airborne;
    if (airborne) airborne_contacts += static_cast<int>(c.row(f).sum());
  }
  // Two-footed jumps: mostly both feet down, some frames in flight, and no contact in the air.
  EXPECT_GT(both, c.rows() / 2);
  EXPECT_GT(flight, 10);
  EXPECT_EQ(airborne_contacts, 0);
  // A stricter speed tolerance plants no more frames.
  const Eigen::MatrixXd strict =
      motion::detect_contacts(r.motion, r.fk, r.feet, r.up, floor, 0.03, 0.05);
  EXPECT_LE(strict.sum(), c.sum());
  EXPECT_GT(strict.sum(), 0.0);
}
