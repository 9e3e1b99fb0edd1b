// The foot lock: feet in contact stay where they were planted, through a two-bone IK on each leg
// (hip, knee, ankle), blended out after each contact so the leg never snaps (ALGORITHM.md §1,
// "Feet").
#pragma once

#include <Eigen/Core>

#include "mamm/motion/feet.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::motion {

/// Settings of foot_lock.
struct FootLockOptions {
  /// A contact weight at or above this counts as planted: 0.3, where the locked outputs of the
  /// clean-motion cases (bench_clean_motion) came within the original's foot skate on the CMU and
  /// SecondLife clips (0.5 left half the low frames sliding). Default: 0.3.
  double threshold = 0.3;
  /// Frames over which the lock is blended out after a contact ends. Default: 4.
  int blend_frames = 4;
  /// The output loops: contacts may run across the last frame into the first. Default: false.
  bool loop = false;
  /// The original's swing clearance (swing_clearance). Given, a foot that is not planted and
  /// passes lower than the original's feet keep at its speed is lifted to that height; empty (the
  /// default): no lift.
  SwingClearance swing;
};

/// `motion` with every planted foot held still: for each leg and each run of frames whose ankle or
/// toe contact weight (contacts columns of the leg's ankle and toe, in Feet::contact_joints()
/// order) is at or above options.threshold, the run pins the joint planted more of the run (the
/// toe: heel lifted or flat foot; the ankle: heel strike), whose target is its position at the
/// run's first frame projected to the ground plane, at its own height per frame (so heel lifts
/// remain); the ankle moves by the pin's correction. Hip and knee rotations are solved by a
/// two-bone IK (knee bends in the plane it already bends in, bone lengths kept exactly), and the
/// ankle's global orientation is kept, so the foot does not tilt (also in the blends) and the toe
/// moves with the ankle. Root motion and every other joint are unchanged. Out-of-reach targets are
/// approached as far as the leg reaches (the leg straightens, never flips). Pure.
///
/// Blending: a run's lock starts where the input's ankle is, so frames before a run are left as
/// they are. After a run the ankle's target is the input's ankle moved by the offset the run ended
/// with (its spot minus the input's ankle at its last frame), and the IK result is slerped with the
/// input (hip and knee local rotations) with a smoothstep weight that falls from 1 to 0 over
/// options.blend_frames frames: the correction fades while the foot lifts off as in the input.
/// (Holding the spot itself through the blend made the knee snap straight at take-off: on the walk
/// with a drift of 0.09 skeleton heights per second, 2.6x the
/// input's largest hip or knee step around a contact's end, against 1.9x this way.)
///
/// Swing clearance (options.swing given): after the lock, every frame of a leg outside its runs
/// whose ankle or toe is lower above options.swing.floor than options.swing.at(its ground speed)
/// needs that difference as a lift. The lift each frame gets is the largest need within
/// blend_frames of it, faded by a smoothstep over that distance, and faded again to 0 towards the
/// nearest planted frame over blend_frames + 1 frames, so it never reaches into a run and never
/// jumps; the same IK then raises the ankle (and the toe with it) by the lift, straight up.
///
/// Loops: a run across the seam is one run; frames after the seam are one loop round further on, so
/// the spot moves back by the root's ground-plane travel over the loop (the last frame's root minus
/// the first's plus one step, the mean of the two steps beside the seam; 0 for a loop in place).
///
/// contacts: #frames by Feet::contact_joints().size() weights in [0, 1] (NaN: not planted).
/// Throws std::invalid_argument when contacts has another shape, blend_frames is negative, or a
/// leg's joints are missing or are not a chain below the root (hip above knee above ankle).
Motion foot_lock(const Motion& motion, const Feet& feet, const Eigen::MatrixXd& contacts,
                 const UpAxis& up, const FootLockOptions& options = {});

}  // namespace mamm::motion
