// What a viewer sees when an output is played: pops, flips, height drift and foot skate
// (ALGORITHM.md §7, the definitions used in our evaluations).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "mamm/motion/feet.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::motion {

/// Figures of an output against its original (same skeleton, same rate).
struct PhysicalQuality {
  /// Output frames whose mean joint displacement from the previous frame (global positions)
  /// exceeds 1.5x the original's largest. With a loop, the seam counts too (the first frame
  /// carried on from the last on the ground plane: shifted by the root's ground-plane travel over
  /// the loop plus one mean step of it).
  int pops = 0;
  /// Output frames whose heading (the hips' left-right axis, from the second leg's hip joint to
  /// the first's, projected on the ground plane; the root's rotated local X axis without two legs)
  /// turns by more than max(45 degrees, 1.5x the original's largest turn); with a loop, the seam
  /// counts.
  int flips = 0;
  double largest_turn_degrees = 0.0;           ///< the output's largest heading change per frame
  double original_largest_turn_degrees = 0.0;  ///< the original's
  /// How far the root's height leaves the original's [min, max] range at the worst output frame,
  /// as a fraction of the skeleton height (rest_extent()); 0 when inside.
  double root_height_outside = 0.0;
  /// The same for the lowest point (joints and end sites) of each frame.
  double lowest_height_outside = 0.0;
  /// Mean ground-plane speed of the contact joints (Feet::contact_joints) over consecutive frame
  /// pairs in which the joint is in contact (both frames within 3 % of the skeleton height of the
  /// clip's floor: the original's floor_height), in skeleton heights per second; 0 with no such
  /// pairs or no feet.
  double foot_skate = 0.0;
  double original_foot_skate = 0.0;
  /// foot_skate / original_foot_skate (1 when both are 0; 1e9 when only the original's is 0).
  double foot_skate_ratio = 1.0;
  /// Share of the contact joints' consecutive frame pairs that are in contact (the pairs the foot
  /// skate averages over, out of all pairs), 0 to 1; the original's over its own pairs. A foot
  /// that hovers where the original's stood lowers the output's share (and is left out of its
  /// foot skate, which therefore cannot see it).
  double contact_share = 0.0;
  double original_contact_share = 0.0;
};

/// How playback carries a loop's first frame on from its last (the seam of ALGORITHM.md §7's pops):
/// the root's heading and ground step are extrapolated one frame past the last (its last turn
/// and step), and frame 0 is moved rigidly, a turn about up and a ground-plane shift, so that its
/// root lands there: what a game does when it plays the loop again from where it ended. A point
/// p of frame 0 (global, file units) is carried to turn · (p - first_root) + next_root.
struct SeamCarry {
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();    ///< about the up axis
  Eigen::Vector3d first_root = Eigen::Vector3d::Zero();  ///< frame 0's root on the ground plane
  Eigen::Vector3d next_root = Eigen::Vector3d::Zero();   ///< where it lands on the ground plane
  Eigen::Vector3d operator()(const Eigen::Vector3d& p) const {
    return turn * (p - first_root) + next_root;
  }
  /// A row of global positions (1 by 3·#points, forward_kinematics), every point carried.
  Eigen::RowVectorXd carried(const Eigen::Ref<const Eigen::RowVectorXd>& row) const {
    Eigen::RowVectorXd out(row.size());
    for (Eigen::Index j = 0; j + 2 < row.size(); j += 3)
      out.segment<3>(j) = (*this)(Eigen::Vector3d(row.segment<3>(j).transpose())).transpose();
    return out;
  }
};

/// The carry of a loop `m` whose global joint positions are `fk` (forward_kinematics(m)); the
/// identity with fewer than 3 frames.
SeamCarry seam_carry(const Motion& m, const Eigen::MatrixXd& fk, const UpAxis& up);

/// Measures `output` against `original` (leading T-pose frames of the original already trimmed by
/// the caller). `loop`: the output is a loop (its seam counts for pops and flips). `clip_first`:
/// for an original that is several clips one after another (a library), each clip's first frame;
/// the step from a clip's last frame into the next clip's first is no motion of the original, so
/// it is left out of the original's largest step, largest turn and foot skate. Throws
/// std::invalid_argument when the skeletons differ in joint count or a contact joint is not in
/// the skeleton.
PhysicalQuality physical_quality(const Motion& output, const Motion& original, const Feet& feet,
                                 const UpAxis& up, bool loop = false,
                                 const std::vector<int>& clip_first = {});

}  // namespace mamm::motion
