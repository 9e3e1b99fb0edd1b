// The foot lock: feet in contact stay where they were planted, through a two-bone IK on each leg
// (hip, knee, ankle), blended out after each contact so the leg never snaps (ALGORITHM.md §1,
// "Feet").
#pragma once

#include <Eigen/Core>
#include <vector>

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
  /// The longest gap between two contacts of a leg that foot_lock bridges, seconds (frames:
  /// rounded at the motion's rate): a vote that dips below the threshold for a moment between two
  /// contacts is a blend passing from one patch's planted foot to another's, not a step, and the
  /// lock let the foot slide low along the floor to the next spot (CC 006_15 x a sine: 0.13
  /// skeleton heights in 3 frames at 60 fps). 0.05: over bench_clean_motion's 600 alignments 573
  /// -> 578 clean on the default schedule, 565 -> 574 at --quick, none made worse (0.1: 579 with
  /// one made worse; 0.2: 580 with two). 0: no bridging. FootLockStream does not bridge (the next
  /// contact is not known yet). Default: 0.05.
  double bridge = 0.05;
  /// How far a held spot may lift a planted foot above the input's height, as a fraction of the
  /// skeleton's rest extent. A spot the leg cannot reach is approached as far as the leg reaches,
  /// which leaves the ankle short of it, above the ground, by at most the distance it is out of
  /// reach; so where the spot would be more than this out of reach, it is dragged along towards
  /// the input's foot just far enough (the foot slides) instead. Found on the paper's case (CMU
  /// 01_01 to music): a standing output whose root drifts over contacts of several seconds had
  /// both feet lifted to 0.28 skeleton heights above the original's range (516 of 1441 frames).
  /// 0.03, the contact band of ALGORITHM.md §7's foot skate: over bench_clean_motion --quick's
  /// 600 alignments it took the worst height outside the original's range from 0.41 to 0.094 and
  /// the cases within 2 % from 431 to 489, the clean ones from 173 to 176; 0.01 dragged feet
  /// where 0.03 holds them (clean cases 144). Infinity: the spot is always held. Default: 0.03.
  double lift = 0.03;
  /// The output loops: contacts may run across the last frame into the first. Default: false.
  bool loop = false;
  /// The original's swing clearance (swing_clearance). Given, a foot that is not planted and
  /// passes lower than the original's feet keep at its speed is lifted to that height; empty (the
  /// default): no lift.
  SwingClearance swing;
  /// The root travels with the planted feet (carry_root) before the legs are locked. A blend that
  /// plays the original's steps slower than they were taken (patches starting half a frame apart
  /// per output frame: a time-stretch) still moves the root a whole original frame's step per
  /// frame, so the character glides over feet that cannot stay planted; carrying the root by the
  /// feet makes it travel as far as its steps take it. Default: true.
  bool carry_root = true;
  /// A leg's contact weight at which it starts to carry the root (weight 0 below) and at which it
  /// carries it fully (a smoothstep between). Defaults: 0.3 (threshold's default) and 0.6.
  double carry_from = 0.3;
  double carry_full = 0.6;
  /// A foot that rides along with a travelling root on the floor counts as planted (GlideContacts;
  /// needs `swing`, for its floor). Default: true.
  bool glide = true;
};

/// Contacts for a glide (FootLockOptions::glide): a blend of many phases of a step (a plan spread
/// over a walk or run cycle, as a constant label or a still stretch of control asks for) freezes
/// the pose while the root still travels at the blended speed, so the character slides over the
/// floor with its feet held still under it, and the vote, split between the phases, calls no foot
/// planted (CC 002_03, a run, aligned to labels: both feet in the floor band for 3 s at a time at
/// 1.5 skeleton heights a second, votes 0.27-0.30). A person cannot travel without stepping, so a
/// contact joint that stays in the floor band (within kContactBand of the skeleton's rest extent of
/// `floor`) while its ground-plane step relative to the root is slower, and the root's own faster,
/// than kContactSpeed skeleton heights a second, for k frames in a row, gets the weight
/// smoothstep(k / ramp) if its vote is lower, the run's k counted from 1 at its first frame:
/// planted from the second frame of a glide at the default ramp (4), fully weighted from the
/// fourth. The foot lock then holds the foot and RootCarrier stops the root with it. Causal (frame
/// f from frames up to f), so foot_lock and FootLockStream, which keep one across chunks, give the
/// same weights.
class GlideContacts {
 public:
  /// floor: the clip's floor along up (file units); ramp >= 1 frames.
  GlideContacts(const Feet& feet, const UpAxis& up, double floor, int ramp);
  /// `contacts` (the rows of `motion`'s frames, continuing earlier calls' frames) with each glide's
  /// weight where it is higher. The caller checks the shapes.
  Eigen::MatrixXd raise(const Motion& motion, const Eigen::MatrixXd& contacts);

 private:
  std::vector<int> columns_;
  UpAxis up_;
  double floor_;
  int ramp_;
  bool have_last_ = false;
  Eigen::Vector3d last_root_ = Eigen::Vector3d::Zero();
  /// Per contact joint: its ground-plane position minus the root's, last frame.
  std::vector<Eigen::Vector3d> last_relative_;
  std::vector<int> run_;  ///< per contact joint: frames in a row it has glided
};

/// The root's ground-plane travel taken from the planted feet, frame by frame (causal: frame f
/// needs frames f - 1 and f only). For each frame pair (f - 1, f) and leg, the leg's contact joint
/// (ankle or toe, contacts columns in Feet::contact_joints() order) whose weight, the smaller of
/// the two frames', is the larger carries the root with w = smoothstep((weight - carry_from) /
/// (carry_full - carry_from)): its step is what keeps that joint still on the ground plane, minus
/// the joint's step relative to the root. The legs' weights are scaled down to sum to at most 1
/// (both feet planted: their mean); the rest of the step is the input's own, at the pace the feet
/// set (at most 1; 1 before any foot carried): the ratio of two running sums over the carried
/// frames, of the feet's step lengths and of the input's step lengths times the carried share,
/// each frame weighing 0.3 and the earlier ones 0.7 of what they did:
///   step_f = Σ_l ŵ_l · (−(g(p_l(f) − r(f)) − g(p_l(f−1) − r(f−1)))) + (1 − Σ_l ŵ_l) · pace ·
///   g(r(f) − r(f−1))
/// with p_l a contact joint's and r the root's global position in the input, g the ground-plane
/// part; a step longer than the input's own, g(r(f) − r(f−1)), is shortened to its length (the
/// feet slow a glide down; a step faster than the blend's is a swinging foot that the vote calls
/// planted: on bench_clean_motion --quick, unbounded steps left 104 of 600 outputs with pops, 43
/// bounded). The root's translation (joint 0) keeps its height; its ground position starts at the
/// input's first frame's and adds up the steps. Rotations and every other joint are unchanged, so
/// the whole body moves with the root. Used by foot_lock and FootLockStream (carry_root).
class RootCarrier {
 public:
  RootCarrier(const Feet& feet, const UpAxis& up, const FootLockOptions& options = {});
  /// `motion` with its root carried; `motion` continues the frames of earlier calls (so its first
  /// frame's step is from the last frame of the call before). contacts: #frames by
  /// Feet::contact_joints().size() weights (NaN: not planted). The caller checks the shapes.
  Motion carry(const Motion& motion, const Eigen::MatrixXd& contacts);

 private:
  Feet feet_;
  UpAxis up_;
  double carry_from_, carry_full_;  ///< FootLockOptions::carry_from and carry_full
  bool have_last_ = false;
  double pace_feet_ = 0.0;  ///< the carried steps' length, smoothed (the pace's numerator)
  double pace_own_ = 0.0;   ///< the input's steps' length where carried, smoothed likewise
  Eigen::Vector3d last_input_root_ = Eigen::Vector3d::Zero();  ///< the input's root, last frame
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();  ///< the carried root minus the input's
  Eigen::VectorXd last_weights_;                      ///< last frame's contacts row
  Eigen::MatrixXd last_relative_;  ///< 3 by #contact joints: each one's position minus the root's
};

/// The state of one leg's flat-foot heading hold between frames (foot_lock's "Flat feet").
struct HeadingHoldState {
  bool holding = false;                            ///< the last frame was flat
  Eigen::Vector3d held = Eigen::Vector3d::Zero();  ///< the held heading (unit, ground plane)
  double angle = 0.0;  ///< the turn at the last flat frame (radians about up)
  int since = -1;      ///< frames since the last flat frame; -1: none yet
};

/// `motion` with every planted foot held still: for each leg and each run of frames whose ankle or
/// toe contact weight (contacts columns of the leg's ankle and toe, in Feet::contact_joints()
/// order) is at or above options.threshold, the run pins the joint planted more of the run (the
/// toe: heel lifted or flat foot; the ankle: heel strike), whose target is its position at the
/// run's first frame projected to the ground plane, at its own height per frame (so heel lifts
/// remain); the ankle moves by the pin's correction. Frame by frame through the run, the spot is
/// kept while the leg reaches it to within options.lift: where it would not, it moves on the ground
/// plane towards the input's pin just far enough (a slide), so a long contact under a drifting
/// root never stretches the leg up off the ground. Hip and knee rotations are solved by a
/// two-bone IK (knee bends in the plane it already bends in, bone lengths kept exactly), and the
/// ankle's global orientation is kept, so the foot does not tilt (also in the blends) and the toe
/// moves with the ankle. First, with options.glide and options.swing (the defaults in the
/// pipeline), the glides are planted (GlideContacts: a foot that rides with a travelling root on
/// the floor); then, with options.carry_root (the default), the root is carried by the planted feet
/// (RootCarrier); then the legs are locked on that motion, and its root motion and every joint off
/// the legs' chains are unchanged. Out-of-reach targets are approached as far as the leg reaches
/// (the leg straightens, never flips). Pure.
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
/// Short gaps: a gap of at most options.bridge seconds between two runs of a leg is planted too,
/// so the two runs are one, held at the first one's spot (dragged where the leg would not reach).
///
/// Flat feet: where both the ankle and the toe of a leg are planted (each contact weight at or
/// above options.threshold), the foot keeps the heading (the ground-plane direction from ankle to
/// toe) it had at the first such frame: the ankle's global orientation is turned about the up axis
/// by the difference, and the ankle's target moves so that the run's pin stays on its spot, so
/// neither joint sweeps round the other as a blend of feet facing different ways turns the foot.
/// The turn is at most 30 degrees from the input's (the held heading is dragged along beyond
/// that, so the ankle never twists further); after the flat frames it eases out by a smoothstep
/// over blend_frames frames, and a flat stretch that starts in the fade starts from the turn
/// reached. Loops hold a stretch across the seam as one, the next round's heading turned as
/// playback turns it (a loop flat on every frame is not held). bench_clean_motion: 560 -> 564
/// clean of 600 on the default schedule, 547 -> 561 at --quick, none made worse (45 degrees: the
/// same cases). The stream lock holds it frame by frame, the same way.
///
/// Swing clearance (options.swing given): after the lock, every frame of a leg outside its runs
/// whose ankle or toe is lower above options.swing.floor than options.swing.at(its ground speed)
/// needs that difference as a lift. The lift each frame gets is the largest need within
/// blend_frames of it, faded by a smoothstep over that distance, and faded again to 0 towards the
/// nearest planted frame over 2 frames (half the lift in the frame next to a contact, all of it in
/// the one after: a foot leaves the floor at once, and lands from above it), so it never reaches
/// into a run; the same IK then raises the ankle (and the toe with it) by the lift, straight up.
/// (Faded over blend_frames + 1 frames, the toes of a blend slid along the floor beside every
/// contact: bench_clean_motion's outputs within 1.2x the original's skate were 508 of 600 on the
/// default schedule, 563 now.)
///
/// Ground (options.swing.ground finite): last, at every frame where the lowest point of a leg's
/// foot (foot_joints and their end sites) is below options.swing.ground, the lowest the original's
/// feet reach, the same IK lifts the ankle straight up by the difference, so that the foot rests
/// on it; frames above it are left as they are. A blend of poses can put a foot through the floor
/// further than any original frame did (the standing leg of a Character Creator kick: toes 0.09
/// skeleton heights below); over bench_clean_motion's 600 alignments this took the cases with the
/// lowest joint within 2 % of the original's range from 508 to 593 (default schedule).
///
/// A foot on the floor (options.swing.stance_top finite): after the ground, at every frame whose
/// legs' feet all have their lowest points higher than options.swing.stance_top (the highest the
/// original's lowest foot reaches) plus 1 % of the skeleton height, every leg's ankle is lowered
/// straight down by the lowest foot's excess through the same IK, as far as the leg reaches, so
/// the lower foot comes down to that height; the same amount on every leg keeps the pass
/// continuous where the lower foot changes legs. A blend of two phases of a walk can lift both
/// feet at once where the original always kept one down (CMU 131_01: both toes 0.06 skeleton
/// heights above its floor, where its lowest foot never rose above 0.03). bench_clean_motion:
/// outputs with the lowest joint outside the original's range by more than 2 % 10 -> 1 of 600
/// on the default schedule, clean 564 -> 573; --quick 561 -> 565; none made worse. FootLockStream
/// applies it frame by frame, the same way.
///
/// Loops: a run across the seam is one run; frames after the seam are one loop round further on, so
/// the spot moves back by the root's ground-plane travel over the loop (the last frame's root minus
/// the first's plus one step, the mean of the two steps beside the seam; 0 for a loop in place).
///
/// contacts: #frames by Feet::contact_joints().size() weights in [0, 1] (NaN: not planted).
/// Throws std::invalid_argument when contacts has another shape, blend_frames is negative, lift is
/// negative (or NaN), or a leg's joints are missing or are not a chain below the root (hip above
/// knee above ankle).
Motion foot_lock(const Motion& motion, const Feet& feet, const Eigen::MatrixXd& contacts,
                 const UpAxis& up, const FootLockOptions& options = {});

/// The foot lock of a motion that arrives a few frames at a time and whose frames, once locked,
/// never change (the lines `mamm stream` writes as it goes; docs/streaming.md, "Foot lock"). It
/// is foot_lock made causal: frame f is locked from frames up to f only, so the frames of all
/// lock() calls together do not depend on how the motion was chunked.
///
/// Per leg and frame, as foot_lock: planted where the ankle's or the toe's weight is at or above
/// options.threshold; a run's spot is its pinned joint's ground position at the run's first frame
/// (so the lock starts where the input's foot is: no blend in is needed), dragged along frame by
/// frame where the leg would not reach it to within options.lift; inside a run the ankle is moved
/// so that the pin stays on its spot; for options.blend_frames frames after a run the
/// correction the run ended with is faded out by the same smoothstep slerp; the same two-bone IK
/// (bone lengths kept, the knee in its own bend plane, the ankle's global orientation kept).
/// What differs, because later frames are not known:
///  - short gaps are not bridged (options.bridge is not used);
///  - the pinned joint is chosen at the run's first frame (the toe where its weight there is above
///    the ankle's, else the ankle; foot_lock picks the joint planted more of the whole run), and
///    passes to the other joint inside the run when that one's weight is higher (a heel strike
///    rolling onto the toes), its spot then where the lock has it, so the correction goes on
///    unchanged;
///  - the swing clearance (options.swing given) looks back only: a frame's need (the clearance at
///    the ankle's or toe's ground speed, from the frame before, minus its height) is spread
///    forward over blend_frames frames by the same smoothstep fade, and faded in after each run
///    over 2 frames as in foot_lock; it is not faded out before the next run (not known yet), so
///    a lifted foot comes down in the frame its run starts (clearances are small at the low speeds
///    of a foot about to land).
/// The ground (options.swing.ground) is applied frame by frame, as foot_lock does.
/// options.loop must be false.
class FootLockStream {
 public:
  /// Throws std::invalid_argument when options.blend_frames or options.lift is negative (or lift
  /// NaN), or options.loop is set.
  FootLockStream(const Feet& feet, const UpAxis& up, const FootLockOptions& options = {});

  /// The next #frames(motion) frames locked. `motion` continues the frames of earlier calls (the
  /// same skeleton); contacts: its #frames by Feet::contact_joints().size() weights in [0, 1]
  /// (NaN: not planted). Throws std::invalid_argument as foot_lock does (contacts of another
  /// shape, a leg that is not a chain below the root), and when the joint count changes.
  Motion lock(const Motion& motion, const Eigen::MatrixXd& contacts);

  int frames() const { return frames_; }  ///< frames locked so far

 private:
  /// One leg's state between frames.
  struct LegState {
    HeadingHoldState heading;                        ///< the flat foot's heading hold
    bool in_run = false;                             ///< the last frame was planted
    int pin = -1;                                    ///< the current or last run's pinned joint
    Eigen::Vector3d spot = Eigen::Vector3d::Zero();  ///< its ground position (file units)
    Eigen::Vector3d end_offset = Eigen::Vector3d::Zero();  ///< spot - pin at the last planted frame
    int since_run = -1;        ///< frames since the last planted frame; -1: none yet
    bool have_normal = false;  ///< the bend tracker's state (foot_lock's BendTracker)
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< last bend normal, in the hip's frame
    // The swing lift's state: the lift pass's bend tracker, the last locked frame's ankle and toe
    // positions (for their speeds), the needs of the last blend_frames frames (newest last).
    bool have_lift_normal = false;
    Eigen::Vector3d lift_normal = Eigen::Vector3d::Zero();
    bool have_last = false;
    Eigen::Vector3d last_ankle = Eigen::Vector3d::Zero(), last_toe = Eigen::Vector3d::Zero();
    std::vector<double> needs;
    // The ground pass's bend tracker, and the pass's that keeps a foot on the floor.
    bool have_ground_normal = false;
    Eigen::Vector3d ground_normal = Eigen::Vector3d::Zero();
    bool have_descend_normal = false;
    Eigen::Vector3d descend_normal = Eigen::Vector3d::Zero();
  };
  /// The swing clearance's lift of one leg over the frames of `out` (the lock's result), in place.
  void lift_stream_leg(const Leg& leg, LegState& st, const Eigen::MatrixXd& contacts,
                       Eigen::Index ankle_column, Eigen::Index toe_column,
                       const std::vector<int>& since_run, Motion& out);
  Feet feet_;
  UpAxis up_;
  FootLockOptions options_;
  std::vector<LegState> legs_;
  RootCarrier carrier_;
  GlideContacts glide_;
  int frames_ = 0;
  int joints_ = -1;
};

}  // namespace mamm::motion
