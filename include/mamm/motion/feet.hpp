// Feet: the leg joints of a skeleton, the floor of a clip, and when each foot is planted.
// ALGORITHM.md §1 ("Feet") and §7 ("foot skate"). Lengths in file units, heights along UpAxis.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::motion {

/// One leg: the chain a two-bone IK moves (hip -> knee -> ankle) and the contact joints.
struct Leg {
  std::string side;  ///< "left" or "right" (or "leg N" when the names do not say)
  int hip = -1;      ///< upper-leg joint (thigh): the first bone of the IK starts here
  int knee = -1;     ///< lower-leg joint (calf, shin): the second bone starts here
  int ankle = -1;    ///< foot joint: the IK's target
  int toe = -1;      ///< toe joint below the ankle, -1 when the skeleton has none
};

/// The legs found in a skeleton.
struct Feet {
  std::vector<Leg> legs;  ///< usually two; empty when none was found
  std::string how;        ///< how they were found ("names (CMU/cgspeed)", "topology", or why none)

  bool found() const { return !legs.empty(); }
  /// The contact joints: every leg's ankle and, where there is one, its toe (the §7 "foot and toe
  /// joints"), in leg order.
  std::vector<int> contact_joints() const;
};

/// Finds the legs by joint names first (CMU/cgspeed "LeftUpLeg/LeftLeg/LeftFoot/LeftToeBase",
/// Character Creator "CC_Base_L_Thigh/_Calf/_Foot/_ToeBase", SecondLife/Poser
/// "lThigh/lShin/lFoot", and common variants such as "LeftThigh", "l_knee", "mixamorig:LeftFoot"),
/// skipping twist and share bones; else by topology (the two chains of at least three joints that
/// leave the pelvis downwards in the rest pose, given `up`). No legs when neither works (`how` says
/// why). The CLI's `mamm inspect` prints the result.
Feet find_feet(const Skeleton& skeleton, const UpAxis& up);

/// The clip's floor: the 2nd percentile of the contact joints' heights over all frames (file
/// units along `up`; every joint's when `feet` has none; 0 with no frames). `fk` is
/// forward_kinematics(motion).
double floor_height(const Eigen::MatrixXd& fk, const Feet& feet, const UpAxis& up);

/// Per frame and contact joint (#frames by feet.contact_joints().size(), 1 = in contact, 0 = not):
/// the joint is at most `height_tolerance` (a fraction of the skeleton height, rest_extent()) above
/// `floor` (or anywhere below it) and moves on the ground plane slower than `speed_tolerance`
/// skeleton heights per second (central differences; the ends one-sided; a single frame counts as
/// still).
Eigen::MatrixXd detect_contacts(const Motion& motion, const Eigen::MatrixXd& fk, const Feet& feet,
                                const UpAxis& up, double floor, double height_tolerance = 0.03,
                                double speed_tolerance = 0.15);

}  // namespace mamm::motion
