// Feet: the leg joints of a skeleton, the floor of a clip, and when each foot is planted.
// ALGORITHM.md §1 ("Feet") and §7 ("foot skate"). Lengths in file units, heights along UpAxis.
#pragma once

#include <Eigen/Core>
#include <limits>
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

/// ALGORITHM.md §7's contact band: a contact joint at most this fraction of the skeleton height
/// (rest_extent()) above the clip's floor is on it (detect_contacts, the foot skate, the glides).
inline constexpr double kContactBand = 0.03;
/// A contact joint on the floor slower than this many skeleton heights a second may be planted
/// (detect_contacts; a foot still under a travelling root, GlideContacts).
inline constexpr double kContactSpeed = 0.15;

/// Per frame and contact joint (#frames by feet.contact_joints().size(), 1 = in contact, 0 = not):
/// the joint is at most `height_tolerance` (a fraction of the skeleton height, rest_extent()) above
/// `floor` (or anywhere below it) and moves on the ground plane slower than `speed_tolerance`
/// skeleton heights per second (central differences; the ends one-sided; a single frame counts as
/// still). A leg with fewer than 3 such frames over its ankle and toe (a retargeted run whose
/// planted feet stand 3-6 % of the height above the floor its toes dip to in the swing: CMU 02_03
/// in the Character Creator family) is read at its joints' own stance heights instead: each joint's
/// still frames up to 10 % of the height above the floor give its stance height (their 10th
/// percentile), and the band of `height_tolerance` starts there.
Eigen::MatrixXd detect_contacts(const Motion& motion, const Eigen::MatrixXd& fk, const Feet& feet,
                                const UpAxis& up, double floor,
                                double height_tolerance = kContactBand,
                                double speed_tolerance = kContactSpeed);

/// How high a clip keeps its moving feet above its floor, by speed. A blend of patches at different
/// phases of a step flattens the swing: the blended foot passes lower, and faster, than the
/// original's ever does, and it skims the floor (measured on the Character Creator walk 002_01
/// aligned to a 12 s sine: its moving feet at 2.0 % of the skeleton height above the floor where
/// the original's keep 3.0 %). foot_lock lifts such a foot back to this clearance.
struct SwingClearance {
  double floor = 0.0;  ///< the clip's floor (floor_height), file units along up
  /// Bin lower edges, file units per second, increasing; bin i holds speeds from min_speed[i] to
  /// min_speed[i + 1] (the last bin has no upper edge).
  std::vector<double> min_speed;
  /// Per bin: the 10th percentile of the heights above `floor` of the contact joints' frames whose
  /// ground-plane speed lies in the bin, file units (never negative); from 0.6 skeleton heights a
  /// second on at least 0.031 skeleton heights, just above ALGORITHM.md §7's 3 % contact band (a
  /// foot that fast is swinging).
  std::vector<double> height;
  /// The lowest the clip's feet reach: the lowest height along up, over the clip's frames, of any
  /// leg's foot point (foot_joints and their end sites), file units; -infinity without feet. The
  /// foot lock lifts an output foot whose lowest point would pass below it (foot_lock: "Ground").
  double ground = -std::numeric_limits<double>::infinity();
  /// The highest the clip's lowest foot reaches: over the clip's frames, the largest of each
  /// frame's lowest foot point over its legs (file units along up); +infinity without feet. A
  /// clip that always keeps a foot on the floor has it a little above its floor, one that jumps
  /// has it at the jump's height. The foot lock brings an output frame whose feet are all
  /// higher than this back down towards it (foot_lock: "A foot on the floor").
  double stance_top = std::numeric_limits<double>::infinity();

  bool empty() const { return min_speed.empty(); }
  /// The height above the floor that nine in ten of the clip's contact-joint frames moving at
  /// `speed` (file units per second) keep: the value of the bin holding `speed`, or of the fastest
  /// bin past it; 0 below the first bin (a slow foot may rest on the floor) and when empty.
  double at(double speed) const;
};

/// A leg's foot: its ankle and every joint below it (toes, toe tips), in joint order.
std::vector<int> foot_joints(const Skeleton& skeleton, const Leg& leg);

/// The height along `up` (file units) of the lowest of `joints` and their end sites at frame f of
/// `motion` (`fk` = forward_kinematics(motion)); +infinity for no joints.
double lowest_point(const Motion& motion, const Eigen::MatrixXd& fk, int f,
                    const std::vector<int>& joints, const UpAxis& up);

/// The ground-plane speed of joint j at every frame of `fk` (file units per second, central
/// differences, the ends one-sided; circularly with `loop`), as detect_contacts measures it.
std::vector<double> ground_speeds(const Eigen::MatrixXd& fk, int j, const UpAxis& up, double fps,
                                  bool loop = false);

/// The swing clearance of a clip (`fk` = forward_kinematics(motion), `floor` its floor_height).
/// Bins start at 0.15, 0.3, 0.6, 1.2 and 2.4 skeleton heights per second (0.15 is detect_contacts'
/// speed tolerance: slower feet count as planted); a bin with fewer than 10 frames is left out, so
/// its speeds take the next slower bin's value (or none, below the first). Empty without feet.
/// Its ground is the lowest lowest_point of the legs' foot_joints over the clip's frames, its
/// stance_top the highest of each frame's lowest.
SwingClearance swing_clearance(const Motion& motion, const Eigen::MatrixXd& fk, const Feet& feet,
                               const UpAxis& up, double floor);

}  // namespace mamm::motion
