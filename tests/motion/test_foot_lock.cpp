#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <numbers>
#include <vector>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/foot_lock.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/up_axis.hpp"
#include "test_data.hpp"

using namespace mamm;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

motion::Motion walk() { return io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string()); }

/// The CMU legs, by hand (find_feet is not what these tests are about).
motion::Feet cmu_feet(const motion::Skeleton& s) {
  motion::Feet feet;
  for (const char* side : {"Left", "Right"}) {
    motion::Leg leg;
    leg.side = side;
    leg.hip = s.find(std::string(side) + "UpLeg");
    leg.knee = s.find(std::string(side) + "Leg");
    leg.ankle = s.find(std::string(side) + "Foot");
    leg.toe = s.find(std::string(side) + "ToeBase");
    feet.legs.push_back(leg);
  }
  feet.how = "names (test)";
  return feet;
}

int column_of(const motion::Feet& feet, int joint) {
  const std::vector<int> c = feet.contact_joints();
  return static_cast<int>(std::find(c.begin(), c.end(), joint) - c.begin());
}

Vector3d at(const Eigen::MatrixXd& fk, int f, int j) {
  return fk.block<1, 3>(f, 3 * j).transpose();
}
Vector3d ground(const Vector3d& v, const Vector3d& up) { return v - v.dot(up) * up; }

Quaterniond global_rotation(const motion::Motion& m, int f, int j) {
  Quaterniond q = m.rotation(f, j);
  for (int p = m.skeleton.joints[j].parent; p >= 0; p = m.skeleton.joints[p].parent) {
    q = m.rotation(f, p) * q;
  }
  return q;
}

/// A frame of the walk where the left foot is down, as far ahead of (or behind) its hip on the
/// ground plane as any such frame.
int planted_frame(const motion::Motion& m, const motion::Feet& feet, const motion::UpAxis& up) {
  const Eigen::MatrixXd fk = motion::forward_kinematics(m);
  const motion::Leg& leg = feet.legs[0];
  const Vector3d u = up.vector();
  double lowest = 1e300;
  for (int f = 0; f < m.frames(); ++f) lowest = std::min(lowest, at(fk, f, leg.ankle).dot(u));
  const double tol = 0.02 * m.skeleton.rest_extent();
  int best = -1;
  double best_offset = -1.0;
  for (int f = 0; f < m.frames(); ++f) {
    if (at(fk, f, leg.ankle).dot(u) > lowest + tol) continue;
    const double o = ground(at(fk, f, leg.ankle) - at(fk, f, leg.hip), u).norm();
    if (o > best_offset) best_offset = o, best = f;
  }
  return best;
}

/// `frames` frames of frame `pose` of `m`, the root moved by (f - still) * step on each frame f.
motion::Motion frozen(const motion::Motion& m, int pose, int frames, int still,
                      const Vector3d& step) {
  motion::Motion out;
  out.skeleton = m.skeleton;
  out.fps = m.fps;
  out.resize(frames);
  for (int f = 0; f < frames; ++f) {
    out.translations.row(f) = m.translations.row(pose);
    for (int j = 0; j < m.joints(); ++j) out.rotation(f, j) = m.rotation(pose, j);
    out.translations.block<1, 3>(f, 0) += (static_cast<double>(f - still) * step).transpose();
  }
  return out;
}

/// The slide of the tests: the left foot planted ahead of the hip, the root carried over it.
struct Slide {
  motion::Motion original, input;
  motion::Feet feet;
  motion::UpAxis up;
  Vector3d offset;  ///< the ankle's ground-plane offset from its hip in the held pose
  int pose = -1;
};

Slide make_slide(int frames, int still, double steps_over_offset, double sign = 1.0) {
  Slide s;
  s.original = walk();
  s.up = motion::guess_up_axis(s.original);
  s.feet = cmu_feet(s.original.skeleton);
  s.pose = planted_frame(s.original, s.feet, s.up);
  const Eigen::MatrixXd fk = motion::forward_kinematics(s.original);
  const motion::Leg& leg = s.feet.legs[0];
  s.offset = ground(at(fk, s.pose, leg.ankle) - at(fk, s.pose, leg.hip), s.up.vector());
  const Vector3d step = sign * s.offset / steps_over_offset;
  s.input = frozen(s.original, s.pose, frames, still, step);
  return s;
}

/// The bend normal of a leg: (knee - hip) x (ankle - knee), unit.
Vector3d bend(const Eigen::MatrixXd& fk, int f, const motion::Leg& leg) {
  const Vector3d hk = at(fk, f, leg.knee) - at(fk, f, leg.hip);
  const Vector3d ka = at(fk, f, leg.ankle) - at(fk, f, leg.knee);
  return hk.cross(ka).normalized();
}

double bone(const Eigen::MatrixXd& fk, int f, int a, int b) {
  return (at(fk, f, a) - at(fk, f, b)).norm();
}

/// Contacts of `frames` frames (all four columns) with the slide's left ankle planted on frames
/// first .. first + count - 1.
Eigen::MatrixXd left_ankle_planted(const Slide& s, int frames, int first, int count) {
  Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(frames, 4);
  contacts.block(first, column_of(s.feet, s.feet.legs[0].ankle), count, 1).setOnes();
  return contacts;
}

/// The lock's options without carrying the root (RootCarrier): the tests of the legs' IK, its
/// drag, blends and swing lift move the root as the blend would and hold the feet against it.
motion::FootLockOptions legs_only() {
  motion::FootLockOptions o;
  o.carry_root = false;
  return o;
}

}  // namespace

TEST(FootLock, SlidingFootStaysPlanted) {
  // 30 frames of one pose, the root carried 2x the foot's lead over the contact (frames 5..24):
  // the hip passes over the planted foot, so every target is in reach.
  const Slide s = make_slide(30, 5, 19.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  const double height = s.input.skeleton.rest_extent();
  const Vector3d up = s.up.vector();
  const Eigen::MatrixXd contacts = left_ankle_planted(s, 30, 5, 20);
  const motion::Motion out = motion::foot_lock(s.input, s.feet, contacts, s.up, legs_only());

  const Eigen::MatrixXd fk0 = motion::forward_kinematics(s.input);
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  const Vector3d planted = ground(at(fk0, 5, leg.ankle), up);
  const Vector3d toe_planted = ground(at(fk0, 5, leg.toe), up);
  double skate_before = 0.0, skate_after = 0.0, toe_after = 0.0;
  for (int f = 5; f < 25; ++f) {
    skate_before = std::max(skate_before, (ground(at(fk0, f, leg.ankle), up) - planted).norm());
    skate_after = std::max(skate_after, (ground(at(fk, f, leg.ankle), up) - planted).norm());
    toe_after = std::max(toe_after, (ground(at(fk, f, leg.toe), up) - toe_planted).norm());
    // Heights as they were: heel lifts stay.
    EXPECT_NEAR(at(fk, f, leg.ankle).dot(up), at(fk0, f, leg.ankle).dot(up), 1e-9 * height);
    EXPECT_LT(
        global_rotation(out, f, leg.ankle).angularDistance(global_rotation(s.input, f, leg.ankle)),
        1e-9)
        << "frame " << f;
  }
  std::cout << "[ figures  ] slide " << skate_before / height << " of the skeleton height before, "
            << skate_after / height << " after (toe " << toe_after / height << ")\n";
  EXPECT_GT(skate_before, 0.1 * height);  // the slide is there to see
  EXPECT_LT(skate_after, 1e-6 * height);
  EXPECT_LT(toe_after, 1e-6 * height);  // the whole foot stays, not just the ankle
  for (int f = 0; f < 30; ++f) {
    EXPECT_NEAR(bone(fk, f, leg.hip, leg.knee), bone(fk0, f, leg.hip, leg.knee), 1e-9);
    EXPECT_NEAR(bone(fk, f, leg.knee, leg.ankle), bone(fk0, f, leg.knee, leg.ankle), 1e-9);
    // The ankle's global orientation is kept in the blends too.
    EXPECT_LT(
        global_rotation(out, f, leg.ankle).angularDistance(global_rotation(s.input, f, leg.ankle)),
        1e-9);
    // Root motion and every joint off the left leg's chain are untouched.
    EXPECT_EQ(out.translations.row(f), s.input.translations.row(f));
    for (int j = 0; j < out.joints(); ++j) {
      if (j == leg.hip || j == leg.knee || j == leg.ankle) continue;
      EXPECT_EQ(out.rotation(f, j).coeffs(), s.input.rotation(f, j).coeffs())
          << "frame " << f << " joint " << j;
    }
  }
  // Before the run (the lock starts where the foot is) and past its blend (frame 29) the leg is
  // the input's; the blend (frames 25..28) moves it.
  for (const int f : {0, 1, 2, 3, 4, 29}) {
    for (const int j : {leg.hip, leg.knee, leg.ankle}) {
      EXPECT_EQ(out.rotation(f, j).coeffs(), s.input.rotation(f, j).coeffs()) << "frame " << f;
    }
  }
  for (int f = 25; f < 29; ++f)
    EXPECT_GT(out.rotation(f, leg.hip).angularDistance(s.input.rotation(f, leg.hip)), 1e-6);
}

TEST(FootLock, AShortGapBetweenTwoContactsIsBridged) {
  // The slide with its left ankle planted on frames 5..14 and 17..26: a two-frame dip of the vote
  // (1/15 s at 30 fps) is a blend passing from one patch's planted foot to another's. Bridged
  // (the default 0.05 s rounds to 2 frames), the foot stays on its first spot through the gap and
  // the second contact, as one contact; with bridge 0 it is let go in the gap and planted again
  // where the input's foot has slid to. A gap one frame longer is not bridged.
  const Slide s = make_slide(34, 5, 19.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  const Vector3d up = s.up.vector();
  const double height = s.input.skeleton.rest_extent();
  auto contacts_with_gap = [&](int gap) {
    Eigen::MatrixXd c = left_ankle_planted(s, 34, 5, 10);
    c.block(15 + gap, column_of(s.feet, leg.ankle), 12 - gap, 1).setOnes();
    return c;
  };
  auto spread = [&](const motion::Motion& m, int first, int last) {
    const Eigen::MatrixXd fk = motion::forward_kinematics(m);
    const Vector3d a = ground(at(fk, first, leg.ankle), up);
    double d = 0.0;
    for (int f = first; f <= last; ++f)
      d = std::max(d, (ground(at(fk, f, leg.ankle), up) - a).norm());
    return d;
  };
  const motion::Motion bridged =
      motion::foot_lock(s.input, s.feet, contacts_with_gap(2), s.up, legs_only());
  motion::FootLockOptions none = legs_only();
  none.bridge = 0.0;
  const motion::Motion apart = motion::foot_lock(s.input, s.feet, contacts_with_gap(2), s.up, none);
  const motion::Motion longer =
      motion::foot_lock(s.input, s.feet, contacts_with_gap(3), s.up, legs_only());
  std::cout << "[ figures  ] two contacts 2 frames apart: the ankle moves "
            << spread(bridged, 5, 26) / height << " skeleton heights over both bridged, "
            << spread(apart, 5, 26) / height << " let go; 3 frames apart "
            << spread(longer, 5, 26) / height << "\n";
  EXPECT_LT(spread(bridged, 5, 26), 1e-6 * height);
  EXPECT_GT(spread(apart, 5, 26), 0.02 * height);
  EXPECT_GT(spread(longer, 5, 26), 0.02 * height);
  // The rest of the lock is the same: each contact's own frames held still.
  EXPECT_LT(spread(apart, 5, 14), 1e-6 * height);
  EXPECT_LT(spread(apart, 17, 26), 1e-6 * height);
  // A bad bridge is refused by name.
  motion::FootLockOptions bad = legs_only();
  bad.bridge = -1.0;
  EXPECT_THROW(motion::foot_lock(s.input, s.feet, contacts_with_gap(2), s.up, bad),
               std::invalid_argument);
}

TEST(FootLock, NoContactsLeavesTheMotionAsItIs) {
  const motion::Motion m = walk();
  const motion::Feet feet = cmu_feet(m.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(m);
  for (const double weight : {0.0, 0.29}) {
    const Eigen::MatrixXd contacts = Eigen::MatrixXd::Constant(m.frames(), 4, weight);
    const motion::Motion out = motion::foot_lock(m, feet, contacts, up);
    EXPECT_EQ(out.translations, m.translations);
    ASSERT_EQ(out.rotations.size(), m.rotations.size());
    for (size_t i = 0; i < m.rotations.size(); ++i) {
      ASSERT_EQ(out.rotations[i].coeffs(), m.rotations[i].coeffs()) << "rotation " << i;
    }
  }
  // No legs at all: the same.
  const motion::Motion none =
      motion::foot_lock(m, motion::Feet{}, Eigen::MatrixXd(m.frames(), 0), up);
  EXPECT_EQ(none.translations, m.translations);
}

TEST(FootLock, RejectsContactsOfTheWrongShape) {
  const motion::Motion m = walk();
  const motion::Feet feet = cmu_feet(m.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(m);
  EXPECT_THROW(motion::foot_lock(m, feet, Eigen::MatrixXd::Zero(m.frames(), 2), up),
               std::invalid_argument);
  EXPECT_THROW(motion::foot_lock(m, feet, Eigen::MatrixXd::Zero(m.frames() - 1, 4), up),
               std::invalid_argument);
  motion::Feet swapped = feet;
  std::swap(swapped.legs[0].hip, swapped.legs[0].ankle);
  EXPECT_THROW(motion::foot_lock(m, swapped, Eigen::MatrixXd::Zero(m.frames(), 4), up),
               std::invalid_argument);
  motion::FootLockOptions o;
  o.blend_frames = -1;
  EXPECT_THROW(motion::foot_lock(m, feet, Eigen::MatrixXd::Zero(m.frames(), 4), up, o),
               std::invalid_argument);
}

TEST(FootLock, OutOfReachStraightensTheLegWithoutFlippingTheKnee) {
  // The root carried away from the planted foot, 0.6 of the skeleton height over 20 frames, and
  // the spot held however far it gets (lift unbounded): the IK's own out-of-reach behaviour.
  Slide s = make_slide(30, 5, 1.0);
  const double height = s.input.skeleton.rest_extent();
  const Vector3d up = s.up.vector();
  s.input = frozen(s.original, s.pose, 30, 5, -0.03 * height * s.offset.normalized());
  const motion::Leg& leg = s.feet.legs[0];
  const Eigen::MatrixXd contacts = left_ankle_planted(s, 30, 5, 20);
  motion::FootLockOptions held = legs_only();
  held.lift = std::numeric_limits<double>::infinity();
  const motion::Motion out = motion::foot_lock(s.input, s.feet, contacts, s.up, held);
  for (const Quaterniond& q : out.rotations) ASSERT_TRUE(q.coeffs().allFinite());

  const Eigen::MatrixXd fk0 = motion::forward_kinematics(s.input);
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  const double l1 = bone(fk0, 0, leg.hip, leg.knee), l2 = bone(fk0, 0, leg.knee, leg.ankle);
  const Vector3d planted = ground(at(fk0, 5, leg.ankle), up);
  int out_of_reach = 0;
  double worst_turn = 1.0;  // smallest cosine between the output's and the input's bend normals
  for (int f = 0; f < 30; ++f) {
    const Vector3d hip = at(fk, f, leg.hip);
    EXPECT_NEAR(bone(fk, f, leg.hip, leg.knee), l1, 1e-9);
    EXPECT_NEAR(bone(fk, f, leg.knee, leg.ankle), l2, 1e-9);
    // The knee bends to the side it bent to in the input, frame after frame.
    EXPECT_GT(bend(fk, f, leg).dot(bend(fk0, f, leg)), 0.0) << "frame " << f;
    if (f > 0) {
      EXPECT_GT(bend(fk, f, leg).dot(bend(fk, f - 1, leg)), 0.9) << "frame " << f;
    }
    worst_turn = std::min(worst_turn, bend(fk, f, leg).dot(bend(fk0, f, leg)));
    if (f < 5 || f >= 25) continue;
    const Vector3d target = planted + at(fk0, f, leg.ankle).dot(up) * up;
    if ((target - hip).norm() <= l1 + l2) continue;
    ++out_of_reach;
    // Straight, and pointing at the target.
    EXPECT_GT((at(fk, f, leg.ankle) - hip).norm(), (1.0 - 1e-6) * (l1 + l2)) << "frame " << f;
    EXPECT_GT((at(fk, f, leg.ankle) - hip).normalized().dot((target - hip).normalized()),
              1.0 - 1e-12);
  }
  std::cout << "[ figures  ] out of reach on " << out_of_reach
            << " frames; smallest cosine of bend normals output/input " << worst_turn << "\n";
  EXPECT_GT(out_of_reach, 10);
}

TEST(FootLock, ARootDriftingAwayDragsThePlantedFootInsteadOfLiftingIt) {
  // The same drift with the default lift bound (0.03 of the skeleton height): the spot stays
  // while the leg reaches it, then slides after the hip just far enough, so the ankle stays
  // within 0.03 heights of the input's height (the held spot lifted it: the straight leg pointed
  // up at a spot on the ground far behind), the leg never asks for more than its length plus
  // that, and the foot does not jump: it moves no faster than the root.
  Slide s = make_slide(30, 5, 1.0);
  const double height = s.input.skeleton.rest_extent();
  const Vector3d up = s.up.vector();
  const Vector3d step = -0.03 * height * s.offset.normalized();
  s.input = frozen(s.original, s.pose, 30, 5, step);
  const motion::Leg& leg = s.feet.legs[0];
  const Eigen::MatrixXd contacts = left_ankle_planted(s, 30, 5, 20);
  const motion::Motion out = motion::foot_lock(s.input, s.feet, contacts, s.up, legs_only());
  motion::FootLockOptions held = legs_only();
  held.lift = std::numeric_limits<double>::infinity();
  const motion::Motion stretched = motion::foot_lock(s.input, s.feet, contacts, s.up, held);

  const Eigen::MatrixXd fk0 = motion::forward_kinematics(s.input);
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  const Eigen::MatrixXd fks = motion::forward_kinematics(stretched);
  const Vector3d planted = ground(at(fk0, 5, leg.ankle), up);
  double lifted_when_held = 0.0, lifted = 0.0;
  int dragged = 0;
  for (int f = 5; f < 25; ++f) {
    const double input_height = at(fk0, f, leg.ankle).dot(up);
    lifted = std::max(lifted, std::abs(at(fk, f, leg.ankle).dot(up) - input_height));
    lifted_when_held = std::max(lifted_when_held, at(fks, f, leg.ankle).dot(up) - input_height);
    if ((ground(at(fk, f, leg.ankle), up) - planted).norm() > 1e-6 * height) ++dragged;
    EXPECT_LE((ground(at(fk, f, leg.ankle) - at(fk, f - 1, leg.ankle), up)).norm(),
              step.norm() * (1.0 + 1e-6))
        << "frame " << f;
  }
  std::cout << "[ figures  ] held spot lifted the ankle by " << lifted_when_held / height
            << " of the skeleton height, dragged " << lifted / height << "; dragged on " << dragged
            << " of 20 frames\n";
  EXPECT_GT(lifted_when_held, 0.05 * height);  // what the drag prevents
  EXPECT_LE(lifted, motion::FootLockOptions{}.lift * height * (1.0 + 1e-9));
  EXPECT_GT(dragged, 5);
  EXPECT_LT(dragged, 20);  // held first, while the leg reaches
  // A negative or NaN lift bound is refused.
  motion::FootLockOptions bad;
  bad.lift = -0.01;
  EXPECT_THROW(motion::foot_lock(s.input, s.feet, contacts, s.up, bad), std::invalid_argument);
  bad.lift = std::nan("");
  EXPECT_THROW(motion::foot_lock(s.input, s.feet, contacts, s.up, bad), std::invalid_argument);
}

namespace {

/// Largest angle (radians) between a joint's local rotations on consecutive frames lo..hi.
double largest_step(const motion::Motion& m, int joint, int lo, int hi) {
  double s = 0.0;
  for (int f = std::max(lo, 1); f <= std::min(hi, m.frames() - 1); ++f) {
    s = std::max(s, m.rotation(f, joint).angularDistance(m.rotation(f - 1, joint)));
  }
  return s;
}

/// The walk with a drift added to its root (0.003 skeleton heights per frame, 0.09 per second:
/// the skate a patch blend leaves), its feet planted where the original's are.
motion::Motion drifted(const motion::Motion& original, const motion::UpAxis& up) {
  motion::Motion input = original;
  const Vector3d drift = 0.003 * original.skeleton.rest_extent() * up.vector().unitOrthogonal();
  for (int f = 0; f < input.frames(); ++f)
    input.translations.block<1, 3>(f, 0) += (f * drift).transpose();
  return input;
}

/// The contacts detected in `original`, averaged over 11 frames as a blend of 11-frame patches
/// spreads them (a blend's votes rise and fall over a few frames).
Eigen::MatrixXd blurred_contacts(const motion::Motion& original, const motion::Feet& feet,
                                 const motion::UpAxis& up) {
  const int nf = original.frames();
  const Eigen::MatrixXd fk = motion::forward_kinematics(original);
  const Eigen::MatrixXd sharp =
      motion::detect_contacts(original, fk, feet, up, motion::floor_height(fk, feet, up));
  Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(nf, sharp.cols());
  for (int f = 0; f < nf; ++f) {
    const int lo = std::max(0, f - 5), hi = std::min(nf - 1, f + 5);
    contacts.row(f) = sharp.middleRows(lo, hi - lo + 1).colwise().mean();
  }
  return contacts;
}

}  // namespace

TEST(FootLock, BlendsOutOfEachContactWithoutSnapping) {
  // The walk with a drift added to its root (drifted()).
  const motion::Motion original = walk();
  const motion::Feet feet = cmu_feet(original.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(original);
  const Vector3d u = up.vector();
  const double height = original.skeleton.rest_extent();
  const int nf = original.frames();
  const motion::Motion input = drifted(original, up);

  const Eigen::MatrixXd fk0 = motion::forward_kinematics(original);
  Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(nf, 4);
  for (const motion::Leg& leg : feet.legs) {
    double lowest = 1e300;
    for (int f = 0; f < nf; ++f) lowest = std::min(lowest, at(fk0, f, leg.ankle).dot(u));
    for (int f = 1; f + 1 < nf; ++f) {
      const double speed = ground(at(fk0, f + 1, leg.ankle) - at(fk0, f - 1, leg.ankle), u).norm() *
                           0.5 * original.fps;
      const bool low = at(fk0, f, leg.ankle).dot(u) < lowest + 0.03 * height;
      contacts(f, column_of(feet, leg.ankle)) = low && speed < 0.15 * height ? 1.0 : 0.0;
    }
  }
  // Every contact's end blended out, none bridged (FootLockOptions::bridge: its own test).
  motion::FootLockOptions unbridged = legs_only();
  unbridged.bridge = 0.0;
  const motion::Motion out = motion::foot_lock(input, feet, contacts, up, unbridged);
  const Eigen::MatrixXd fk_in = motion::forward_kinematics(input);
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);

  auto skate =
      [&](const Eigen::MatrixXd& fkm) {  // mean ground speed in contact, heights per second
        double sum = 0.0;
        int count = 0;
        for (const motion::Leg& leg : feet.legs) {
          const int c = column_of(feet, leg.ankle);
          for (int f = 1; f < nf; ++f) {
            if (contacts(f, c) < 0.5 || contacts(f - 1, c) < 0.5) continue;
            sum += ground(at(fkm, f, leg.ankle) - at(fkm, f - 1, leg.ankle), u).norm();
            ++count;
          }
        }
        return count ? sum / count * original.fps / height : 0.0;
      };
  int boundaries = 0;
  double worst_ratio = 0.0;
  for (const motion::Leg& leg : feet.legs) {
    const int c = column_of(feet, leg.ankle);
    for (int f = 1; f < nf; ++f) {
      if ((contacts(f, c) >= 0.5) == (contacts(f - 1, c) >= 0.5)) continue;
      ++boundaries;
      // Around the boundary (its blend and a frame more on each side): the largest step of the hip
      // and knee stays within twice the input's there.
      for (const int joint : {leg.hip, leg.knee}) {
        const double in = largest_step(input, joint, f - 6, f + 6);
        const double o = largest_step(out, joint, f - 6, f + 6);
        worst_ratio = std::max(worst_ratio, o / in);
        EXPECT_LE(o, 2.0 * in) << leg.side << " joint " << joint << " around frame " << f;
      }
    }
  }
  std::cout << "[ figures  ] drifted walk: " << boundaries << " contact boundaries, skate "
            << skate(fk0) << " (original) " << skate(fk_in) << " (drifted) -> " << skate(fk)
            << " heights/s locked; worst step ratio at a boundary " << worst_ratio << "\n";
  EXPECT_GT(boundaries, 10);
  EXPECT_LT(skate(fk), 0.5 * skate(fk_in));

  // The synthetic slide: blending spreads the return to the input over the blend frames instead of
  // one snap at the end of the run.
  const Slide s = make_slide(34, 5, 19.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  Eigen::MatrixXd c2 = Eigen::MatrixXd::Zero(34, 4);
  c2.block(5, column_of(s.feet, leg.ankle), 20, 1).setOnes();
  motion::FootLockOptions hard = legs_only();
  hard.blend_frames = 0;
  const motion::Motion snapped = motion::foot_lock(s.input, s.feet, c2, s.up, hard);
  const motion::Motion smooth = motion::foot_lock(s.input, s.feet, c2, s.up, legs_only());
  const double snap = largest_step(snapped, leg.hip, 0, 33);
  const double blended = largest_step(smooth, leg.hip, 0, 33);
  std::cout << "[ figures  ] slide: largest hip step " << snap << " rad without a blend, "
            << blended << " with 4 blend frames\n";
  EXPECT_LT(blended, 0.4 * snap);
}

TEST(FootLock, LoopLocksARunAcrossTheSeam) {
  // 30 frames, the root moving steadily (a loop that travels); the foot is planted on frames
  // 25..29 and 0..4, one run across the seam. Frame 0 carries on from frame 29 one step further,
  // so in the loop's world the foot stays where it was at frame 25.
  const int nf = 30;
  Slide s = make_slide(nf, 25, 9.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  const Vector3d up = s.up.vector();
  const double height = s.input.skeleton.rest_extent();
  const Vector3d step = s.offset / (9.0 / 2.0);
  Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(nf, 4);
  for (const int f : {25, 26, 27, 28, 29, 0, 1, 2, 3, 4})
    contacts(f, column_of(s.feet, leg.ankle)) = 1.0;
  motion::FootLockOptions o = legs_only();
  o.loop = true;
  const motion::Motion out = motion::foot_lock(s.input, s.feet, contacts, s.up, o);
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(s.input);
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  const Vector3d planted = ground(at(fk0, 25, leg.ankle), up);
  const Vector3d lap = ground(nf * step, up);  // the loop's travel
  double after = 0.0, before = 0.0;
  for (const int f : {25, 26, 27, 28, 29, 0, 1, 2, 3, 4}) {
    const Vector3d shift = f < 25 ? lap : Vector3d::Zero();
    before = std::max(before, (ground(at(fk0, f, leg.ankle), up) + shift - planted).norm());
    after = std::max(after, (ground(at(fk, f, leg.ankle), up) + shift - planted).norm());
  }
  std::cout << "[ figures  ] loop: slide across the seam " << before / height
            << " of the height before, " << after / height << " after\n";
  EXPECT_GT(before, 0.05 * height);
  EXPECT_LT(after, 1e-6 * height);
  for (const Quaterniond& q : out.rotations) ASSERT_TRUE(q.coeffs().allFinite());

  // Without the loop the same contacts are two runs, each held where it starts (frames 0 and 25).
  const motion::Motion open = motion::foot_lock(s.input, s.feet, contacts, s.up, legs_only());
  const Eigen::MatrixXd fko = motion::forward_kinematics(open);
  EXPECT_LT((ground(at(fko, 4, leg.ankle), up) - ground(at(fk0, 0, leg.ankle), up)).norm(),
            1e-6 * height);
  EXPECT_GT((ground(at(fko, 4, leg.ankle), up) + lap - planted).norm(), 0.05 * height);
}

TEST(FootLock, OddInputsStayFinite) {
  const Slide s = make_slide(12, 3, 19.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  const int c = column_of(s.feet, leg.ankle);
  auto finite = [](const motion::Motion& m) {
    return std::all_of(m.rotations.begin(), m.rotations.end(),
                       [](const Quaterniond& q) { return q.coeffs().allFinite(); });
  };
  motion::FootLockOptions o;
  o.blend_frames = 100;  // longer than the clip
  for (const bool loop : {false, true}) {
    o.loop = loop;
    // Planted throughout: one run, held at the first frame's spot.
    const Eigen::MatrixXd all = Eigen::MatrixXd::Ones(12, 4);
    const motion::Motion held = motion::foot_lock(s.input, s.feet, all, s.up, o);
    EXPECT_TRUE(finite(held));
    const Eigen::MatrixXd fk0 = motion::forward_kinematics(s.input);
    const Eigen::MatrixXd fk = motion::forward_kinematics(held);
    const Vector3d up = s.up.vector();
    EXPECT_LT((ground(at(fk, 11, leg.ankle), up) - ground(at(fk0, 0, leg.ankle), up)).norm(), 1e-9);
    // All but one frame, and NaN weights (not planted).
    Eigen::MatrixXd most = all;
    most(6, c) = 0.0;
    most(7, c) = std::nan("");
    EXPECT_TRUE(finite(motion::foot_lock(s.input, s.feet, most, s.up, o)));
  }
  // A single frame.
  motion::Motion one = s.input;
  one.translations.conservativeResize(1, Eigen::NoChange);
  one.rotations.resize(static_cast<size_t>(one.joints()));
  const motion::Motion out = motion::foot_lock(one, s.feet, Eigen::MatrixXd::Ones(1, 4), s.up, o);
  EXPECT_TRUE(finite(out));
  EXPECT_LT(out.rotation(0, leg.hip).angularDistance(one.rotation(0, leg.hip)), 1e-12);
}

TEST(SwingClearance, KnownSpeedAndHeight) {
  // One pose carried along at a steady step: every joint moves at the same ground speed, and the
  // contact joints keep their heights. With the floor 0.01 heights below the lower of ankle and
  // toe, the bin of that speed holds 0.01 heights, and no other bin has frames.
  const Slide s = make_slide(40, 0, 19.0 / 2.0);
  const double height = s.input.skeleton.rest_extent();
  const Vector3d up = s.up.vector();
  const Eigen::MatrixXd fk = motion::forward_kinematics(s.input);
  double lowest = 1e300;
  for (const int j : s.feet.contact_joints()) lowest = std::min(lowest, at(fk, 0, j).dot(up));
  const motion::SwingClearance c =
      motion::swing_clearance(s.input, fk, s.feet, s.up, lowest - 0.01 * height);
  const double speed = ground(s.offset / (19.0 / 2.0), up).norm() * s.input.fps;
  ASSERT_GE(speed, 0.15 * height) << "the slide must move faster than a planted foot";
  ASSERT_EQ(c.min_speed.size(), 1u);
  EXPECT_LE(c.min_speed[0], speed);
  EXPECT_NEAR(c.height[0], 0.01 * height, 1e-9 * height);
  EXPECT_NEAR(c.at(speed), 0.01 * height, 1e-9 * height);
  EXPECT_NEAR(c.at(10.0 * speed), 0.01 * height, 1e-9 * height);  // past the last bin: the last
  EXPECT_EQ(c.at(0.5 * c.min_speed[0]), 0.0);                     // slower than any bin: none

  // A real walk: bins start at 0.15 heights per second and rise; heights never negative.
  const motion::Motion w = walk();
  const motion::UpAxis wu = motion::guess_up_axis(w);
  const motion::Feet wf = cmu_feet(w.skeleton);
  const Eigen::MatrixXd wfk = motion::forward_kinematics(w);
  const motion::SwingClearance wc =
      motion::swing_clearance(w, wfk, wf, wu, motion::floor_height(wfk, wf, wu));
  ASSERT_GE(wc.min_speed.size(), 3u);
  EXPECT_NEAR(wc.min_speed[0], 0.15 * w.skeleton.rest_extent(), 1e-9);
  for (size_t i = 0; i < wc.height.size(); ++i) {
    EXPECT_GE(wc.height[i], 0.0);
    if (i > 0) {
      EXPECT_GT(wc.min_speed[i], wc.min_speed[i - 1]);
    }
  }
  EXPECT_TRUE(motion::swing_clearance(w, wfk, motion::Feet{}, wu, 0.0).empty());
}

namespace {

/// Per frame, the lowest height along `up` of the joints at or below `ankle` and of their end
/// sites, from forward kinematics and end_site_positions (independently of motion::lowest_point).
std::vector<double> foot_bottom(const motion::Motion& m, int ankle, const motion::UpAxis& up) {
  const Eigen::MatrixXd fk = motion::forward_kinematics(m), ends = motion::end_site_positions(m);
  const Vector3d u = up.vector();
  std::vector<bool> below(m.joints());
  std::vector<int> end_of(m.joints(), -1);
  for (int j = 0, e = 0; j < m.joints(); ++j) {
    int a = j;
    while (a >= 0 && a != ankle) a = m.skeleton.joints[a].parent;
    below[j] = a == ankle;
    if (m.skeleton.joints[j].end_site) end_of[j] = e++;
  }
  std::vector<double> out(m.frames(), std::numeric_limits<double>::infinity());
  for (int f = 0; f < m.frames(); ++f) {
    for (int j = 0; j < m.joints(); ++j) {
      if (!below[j]) continue;
      out[f] = std::min(out[f], at(fk, f, j).dot(u));
      if (end_of[j] >= 0) out[f] = std::min(out[f], at(ends, f, end_of[j]).dot(u));
    }
  }
  return out;
}

}  // namespace

TEST(SwingClearance, GroundIsTheLowestPointTheFeetReach) {
  // The walk's ground: the lowest any joint at or below an ankle, or its end site, ever is.
  const motion::Motion w = walk();
  const motion::UpAxis up = motion::guess_up_axis(w);
  const motion::Feet feet = cmu_feet(w.skeleton);
  const Eigen::MatrixXd fk = motion::forward_kinematics(w);
  double want = std::numeric_limits<double>::infinity();
  for (const motion::Leg& leg : feet.legs) {
    for (const double h : foot_bottom(w, leg.ankle, up)) want = std::min(want, h);
  }
  const motion::SwingClearance c =
      motion::swing_clearance(w, fk, feet, up, motion::floor_height(fk, feet, up));
  EXPECT_NEAR(c.ground, want, 1e-9 * w.skeleton.rest_extent());
  EXPECT_LT(c.ground, c.floor);  // the toe tips reach below the contact joints' 2nd percentile
  const std::vector<int> foot = motion::foot_joints(w.skeleton, feet.legs[0]);
  ASSERT_GE(foot.size(), 2u);
  EXPECT_EQ(foot[0], feet.legs[0].ankle);
  EXPECT_NE(std::find(foot.begin(), foot.end(), feet.legs[0].toe), foot.end());
  EXPECT_EQ(std::find(foot.begin(), foot.end(), feet.legs[1].ankle), foot.end());
  // No feet: no ground.
  EXPECT_EQ(motion::swing_clearance(w, fk, motion::Feet{}, up, 0.0).ground,
            -std::numeric_limits<double>::infinity());
}

TEST(FootLock, AFootBelowTheGroundIsLiftedToIt) {
  // A ground at the median of the left foot's lowest points: every frame whose foot reaches
  // below it has that leg's ankle lifted straight up until the foot's lowest point is on it (the
  // foot's orientation and the bones' lengths kept, the ankle's ground-plane path kept); every
  // other frame is left as it was, bit for bit. Nothing planted, no swing clearance: the ground
  // alone. The same frames from the stream, however chunked.
  const motion::Motion w = walk();
  const motion::UpAxis up = motion::guess_up_axis(w);
  const motion::Feet feet = cmu_feet(w.skeleton);
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(w);
  const double height = w.skeleton.rest_extent();
  const Vector3d u = up.vector();
  motion::FootLockOptions o = legs_only();
  std::vector<double> bottoms = foot_bottom(w, feet.legs[0].ankle, up);
  std::nth_element(bottoms.begin(), bottoms.begin() + bottoms.size() / 2, bottoms.end());
  o.swing.ground = bottoms[bottoms.size() / 2];  // the median of the left foot's lowest points
  const Eigen::MatrixXd none = Eigen::MatrixXd::Zero(w.frames(), 4);
  const motion::Motion out = motion::foot_lock(w, feet, none, up, o);
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  int lifted = 0;
  for (const motion::Leg& leg : feet.legs) {
    const std::vector<double> before = foot_bottom(w, leg.ankle, up);
    const std::vector<double> after = foot_bottom(out, leg.ankle, up);
    for (int f = 0; f < w.frames(); ++f) {
      SCOPED_TRACE(leg.side + " frame " + std::to_string(f));
      if (before[f] >= o.swing.ground) {
        for (const int j : {leg.hip, leg.knee, leg.ankle})
          EXPECT_EQ(out.rotation(f, j).coeffs(), w.rotation(f, j).coeffs());
        continue;
      }
      ++lifted;
      EXPECT_NEAR(after[f], o.swing.ground, 1e-6 * height);
      EXPECT_NEAR((at(fk, f, leg.ankle) - at(fk0, f, leg.ankle)).dot(u), o.swing.ground - before[f],
                  1e-6 * height);
      EXPECT_LT(ground(at(fk, f, leg.ankle) - at(fk0, f, leg.ankle), u).norm(), 1e-6 * height);
      EXPECT_LT(
          global_rotation(out, f, leg.ankle).angularDistance(global_rotation(w, f, leg.ankle)),
          1e-9);
      EXPECT_NEAR(bone(fk, f, leg.hip, leg.knee), bone(fk0, f, leg.hip, leg.knee), 1e-9 * height);
      EXPECT_NEAR(bone(fk, f, leg.knee, leg.ankle), bone(fk0, f, leg.knee, leg.ankle),
                  1e-9 * height);
    }
  }
  EXPECT_GT(lifted, w.frames() / 2) << "the test's ground must be above many of the walk's frames";
  EXPECT_EQ(out.translations, w.translations);
  // Without a ground (the default), the same call leaves the walk as it is.
  const motion::Motion plain = motion::foot_lock(w, feet, none, up, legs_only());
  for (int f = 0; f < w.frames(); ++f)
    EXPECT_EQ(plain.rotation(f, feet.legs[0].knee).coeffs(),
              w.rotation(f, feet.legs[0].knee).coeffs());
}

TEST(FootLock, SkimmingFootIsLiftedToTheClearance) {
  // The foot of the slide moves at the root's speed, its ankle and toe at their pose's heights. A
  // clearance 0.02 heights above the higher of the two lifts both to it or above wherever the foot
  // is not planted, straight up (its ground-plane path kept), the leg's bones unchanged; planted
  // frames 14..25 stay as the lock alone leaves them, and the lift fades in and out over two
  // frames without a step.
  const int nf = 40;
  const Slide s = make_slide(nf, 0, 19.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  const double height = s.input.skeleton.rest_extent();
  const Vector3d up = s.up.vector();
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(s.input);
  const double top = std::max(at(fk0, 0, leg.ankle).dot(up), at(fk0, 0, leg.toe).dot(up));
  const double low = std::min(at(fk0, 0, leg.ankle).dot(up), at(fk0, 0, leg.toe).dot(up));
  motion::FootLockOptions o = legs_only();
  o.swing.floor = top - 0.05 * height;
  o.swing.min_speed = {0.15 * height};
  o.swing.height = {0.07 * height};  // 0.02 above the higher joint
  // The slide is a frozen pose travelling with its foot in the floor band: a glide, which
  // GlideContacts would plant (FootLock.ABlendFrozenInMidStepStandsInsteadOfGliding). This test is
  // the lift's.
  o.glide = false;
  Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(nf, 4);
  contacts.block(14, column_of(s.feet, leg.ankle), 12, 1).setOnes();
  const motion::Motion lifted = motion::foot_lock(s.input, s.feet, contacts, s.up, o);
  const motion::Motion locked = motion::foot_lock(s.input, s.feet, contacts, s.up, legs_only());
  const Eigen::MatrixXd fk = motion::forward_kinematics(lifted);
  const Eigen::MatrixXd fkl = motion::forward_kinematics(locked);
  const double clear = o.swing.floor + o.swing.height[0];
  std::vector<double> rises(nf);
  for (int f = 0; f < nf; ++f)
    rises[f] = at(fk, f, leg.ankle).dot(up) - at(fkl, f, leg.ankle).dot(up);
  const double largest_rise = *std::max_element(rises.begin(), rises.end());
  for (int f = 0; f < nf; ++f) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const double rise = rises[f];
    if (f >= 14 && f <= 25) {
      // The frames the lock holds: exactly the lock's, and planted where they were.
      for (const int j : {leg.hip, leg.knee, leg.ankle})
        EXPECT_LT(lifted.rotation(f, j).angularDistance(locked.rotation(f, j)), 1e-12);
      continue;
    }
    EXPECT_GE(rise, -1e-9 * height);
    // The ground-plane path stays; the bones keep their lengths.
    EXPECT_LT((ground(at(fk, f, leg.ankle) - at(fkl, f, leg.ankle), up)).norm(), 1e-6 * height);
    EXPECT_NEAR(bone(fk, f, leg.hip, leg.knee), bone(fkl, f, leg.hip, leg.knee), 1e-9 * height);
    EXPECT_NEAR(bone(fk, f, leg.knee, leg.ankle), bone(fkl, f, leg.knee, leg.ankle), 1e-9 * height);
    if (f <= 14 - 6 || f >= 25 + 6) {  // away from the run and its fades: clear of the floor
      EXPECT_GE(at(fk, f, leg.ankle).dot(up), clear - 1e-6 * height);
      EXPECT_GE(at(fk, f, leg.toe).dot(up), clear - 1e-6 * height);
      EXPECT_NEAR(rise, clear - low, 1e-6 * height);  // the lower joint just clears it
    }
    if (f > 0) {
      // No step: the lift is faded in and out over two frames beside the contact, so it changes
      // by at most about half of itself from one frame to the next (a step would be all of it).
      EXPECT_LE(std::abs(rise - rises[f - 1]), 0.6 * largest_rise);
    }
  }
  // After the run the lock's fade leaves the ankle lower still, so the lift there may be larger.
  EXPECT_GE(largest_rise, clear - low - 1e-6 * height);
  EXPECT_LE(largest_rise, 1.5 * (clear - low));
  // Empty clearance: the lock alone.
  for (int f = 0; f < nf; ++f)
    EXPECT_LT(locked.rotation(f, leg.knee)
                  .angularDistance(motion::foot_lock(s.input, s.feet, contacts, s.up, legs_only())
                                       .rotation(f, leg.knee)),
              1e-15);
}

namespace {

/// Frames [first, first + count) of `m`.
motion::Motion slice(const motion::Motion& m, int first, int count) {
  motion::Motion out = m;
  out.translations = m.translations.middleRows(first, count);
  const size_t nj = static_cast<size_t>(m.joints());
  out.rotations.assign(m.rotations.begin() + static_cast<std::ptrdiff_t>(first * nj),
                       m.rotations.begin() + static_cast<std::ptrdiff_t>((first + count) * nj));
  return out;
}

/// The largest angle (radians) between the same joint's local rotations in `a` and `b` (the same
/// frames and joints).
double largest_rotation_gap(const motion::Motion& a, const motion::Motion& b) {
  double worst = 0.0;
  for (int f = 0; f < a.frames(); ++f) {
    for (int j = 0; j < a.joints(); ++j)
      worst = std::max(worst, a.rotation(f, j).angularDistance(b.rotation(f, j)));
  }
  return worst;
}

/// `m` locked by a FootLockStream fed `chunk` frames at a time, the chunks joined.
motion::Motion stream_locked(const motion::Motion& m, const motion::Feet& feet,
                             const Eigen::MatrixXd& contacts, const motion::UpAxis& up, int chunk,
                             const motion::FootLockOptions& options = {}) {
  motion::FootLockStream lock(feet, up, options);
  motion::Motion out = m;
  out.rotations.clear();
  for (int at = 0; at < m.frames(); at += chunk) {
    const int n = std::min(chunk, m.frames() - at);
    const motion::Motion part = lock.lock(slice(m, at, n), contacts.middleRows(at, n));
    out.translations.middleRows(at, n) = part.translations;
    out.rotations.insert(out.rotations.end(), part.rotations.begin(), part.rotations.end());
  }
  EXPECT_EQ(lock.frames(), m.frames());
  return out;
}

}  // namespace

TEST(FootLockStream, IsTheWholeTakeLockWhereEachRunPinsTheAnkle) {
  // With the ankles' contacts only, every run pins its ankle in both locks, and without a swing
  // clearance the causal lock is foot_lock frame for frame, however the frames are chunked.
  const motion::Motion original = walk();
  const motion::Feet feet = cmu_feet(original.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(original);
  const motion::Motion input = drifted(original, up);
  const int nf = input.frames();
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(original);
  const double floor = motion::floor_height(fk0, feet, up);
  Eigen::MatrixXd contacts = motion::detect_contacts(original, fk0, feet, up, floor);
  for (const motion::Leg& leg : feet.legs) contacts.col(column_of(feet, leg.toe)).setZero();
  ASSERT_GT(contacts.sum(), 40.0);
  // With the root carried (the default) too: the carrier is causal, so both locks see the same
  // carried frames, and their roots are the same bit for bit. The stream does not bridge short
  // gaps (it cannot know the next contact), so the whole take's lock does not either here.
  for (const bool carry : {false, true}) {
    motion::FootLockOptions o = carry ? motion::FootLockOptions{} : legs_only();
    o.bridge = 0.0;
    const motion::Motion whole = motion::foot_lock(input, feet, contacts, up, o);
    for (const int chunk : {1, 7, nf}) {
      const motion::Motion s = stream_locked(input, feet, contacts, up, chunk, o);
      EXPECT_LT(largest_rotation_gap(s, whole), 1e-12)
          << "chunks of " << chunk << (carry ? ", root carried" : "");
      EXPECT_EQ(s.translations, whole.translations);
      if (!carry) {
        EXPECT_EQ(s.translations, input.translations);  // the root is not moved
      }
    }
  }
  // The ground pass is frame by frame too: with a ground the lock reaches (0.03 heights above
  // the lowest the walk's feet reach), the stream is still the whole take's lock.
  motion::FootLockOptions o;
  o.bridge = 0.0;
  o.swing.ground = motion::swing_clearance(original, fk0, feet, up, floor).ground +
                   0.03 * original.skeleton.rest_extent();
  const motion::Motion whole = motion::foot_lock(input, feet, contacts, up, o);
  EXPECT_NE(whole.rotations, motion::foot_lock(input, feet, contacts, up).rotations);
  for (const int chunk : {1, 7, nf}) {
    const motion::Motion s = stream_locked(input, feet, contacts, up, chunk, o);
    EXPECT_LT(largest_rotation_gap(s, whole), 1e-12) << "chunks of " << chunk << ", with a ground";
  }
}

TEST(FootLockStream, ChunkingGivesTheSameFramesAndPlantedFeetStayStill) {
  // The walk's own contacts, toes included, averaged over 11 frames as a blend of 11-frame
  // patches spreads them (a stream's votes rise and fall over a few frames): any chunking gives
  // the same frames bit for bit, and the pinned joint of every run stays on its spot.
  const motion::Motion original = walk();
  const motion::Feet feet = cmu_feet(original.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(original);
  const motion::Motion input = drifted(original, up);
  const int nf = input.frames();
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(original);
  const Eigen::MatrixXd contacts = blurred_contacts(original, feet, up);
  motion::FootLockOptions lifted;
  lifted.swing =
      motion::swing_clearance(original, fk0, feet, up, motion::floor_height(fk0, feet, up));
  ASSERT_FALSE(lifted.swing.empty());
  const motion::Motion one = stream_locked(input, feet, contacts, up, 1);
  const motion::Motion one_lifted = stream_locked(input, feet, contacts, up, 1, lifted);
  for (const int chunk : {5, 13, nf}) {
    const motion::Motion s = stream_locked(input, feet, contacts, up, chunk);
    const motion::Motion sl = stream_locked(input, feet, contacts, up, chunk, lifted);
    ASSERT_EQ(s.rotations.size(), one.rotations.size());
    for (size_t i = 0; i < s.rotations.size(); ++i) {
      ASSERT_EQ(s.rotations[i].coeffs(), one.rotations[i].coeffs()) << "chunks of " << chunk;
      ASSERT_EQ(sl.rotations[i].coeffs(), one_lifted.rotations[i].coeffs())
          << "chunks of " << chunk << ", swing lift";
    }
  }
  // The swing lift raises some frames between contacts, and none inside one; where a run starts,
  // the frame before it is raised by at most 1 % of the skeleton height (the foot comes down).
  int raised = 0;
  double landing = 0.0;
  {
    const Eigen::MatrixXd a = motion::forward_kinematics(one);
    const Eigen::MatrixXd b = motion::forward_kinematics(one_lifted);
    const Vector3d u = up.vector();
    for (const motion::Leg& leg : feet.legs) {
      const int ca = column_of(feet, leg.ankle), ct = column_of(feet, leg.toe);
      for (int f = 0; f < nf; ++f) {
        const double dh = (at(b, f, leg.ankle) - at(a, f, leg.ankle)).dot(u);
        EXPECT_GE(dh, -1e-9) << "frame " << f;
        if (std::max(contacts(f, ca), contacts(f, ct)) >= 0.3) {
          EXPECT_LT(std::abs(dh), 1e-9) << "frame " << f;
        }
        if (dh > 1e-6 * original.skeleton.rest_extent()) ++raised;
        if (f + 1 < nf && std::max(contacts(f + 1, ca), contacts(f + 1, ct)) >= 0.3 &&
            std::max(contacts(f, ca), contacts(f, ct)) < 0.3)
          landing = std::max(landing, dh / original.skeleton.rest_extent());
      }
    }
  }
  std::cout << "[ figures  ] streamed swing lift: " << raised << " frames raised, at most "
            << landing << " heights in the frame before a run\n";
  EXPECT_GT(raised, 0);
  EXPECT_LT(landing, 0.01);
  // Between two planted frames the pinned joint (the ankle or the toe, whichever is planted more;
  // the pin passes from one to the other inside a run) keeps its ground position: the nearer of
  // the two to standing still moves less than a tenth of what it does in the input.
  const Eigen::MatrixXd fk = motion::forward_kinematics(one);
  const Eigen::MatrixXd fk_in = motion::forward_kinematics(input);
  const Vector3d u = up.vector();
  const double height = original.skeleton.rest_extent();
  int pairs = 0;
  double sum = 0.0, sum_in = 0.0;
  for (const motion::Leg& leg : feet.legs) {
    const int ca = column_of(feet, leg.ankle), ct = column_of(feet, leg.toe);
    auto planted = [&](int f) { return std::max(contacts(f, ca), contacts(f, ct)) >= 0.3; };
    auto still = [&](const Eigen::MatrixXd& m, int f) {
      return std::min(ground(at(m, f, leg.ankle) - at(m, f - 1, leg.ankle), u).norm(),
                      ground(at(m, f, leg.toe) - at(m, f - 1, leg.toe), u).norm()) /
             height;
    };
    for (int f = 1; f < nf; ++f) {
      if (!planted(f) || !planted(f - 1)) continue;
      ++pairs;
      sum += still(fk, f);
      sum_in += still(fk_in, f);
    }
  }
  std::cout << "[ figures  ] drifted walk, streamed lock: " << pairs
            << " planted frame pairs, the stiller foot joint moves " << sum / pairs
            << " heights per frame (input " << sum_in / pairs << ")\n";
  EXPECT_GT(pairs, 100);
  EXPECT_LT(sum, 0.1 * sum_in);
}

namespace {

/// The slide's held pose (root still), its left foot turned about the up axis through the ankle
/// by turn(f) radians on each frame f: the ankle stays where it is, the toe swings round it, as a
/// blend of feet facing different ways swings it.
motion::Motion pivoting(const Slide& s, int frames, const std::function<double(int)>& turn) {
  motion::Motion m = frozen(s.original, s.pose, frames, 0, Vector3d::Zero());
  const motion::Leg& leg = s.feet.legs[0];
  const int parent = m.skeleton.joints[static_cast<size_t>(leg.ankle)].parent;
  for (int f = 0; f < frames; ++f) {
    const Quaterniond gp = global_rotation(m, f, parent);
    const Quaterniond yaw(Eigen::AngleAxisd(turn(f), s.up.vector()));
    m.rotation(f, leg.ankle) = (gp.conjugate() * yaw * gp * m.rotation(f, leg.ankle)).normalized();
  }
  return m;
}

/// The signed heading (radians about up) of the left foot's ankle-to-toe line at frame f.
double foot_heading(const Eigen::MatrixXd& fk, int f, const motion::Leg& leg, const Vector3d& up,
                    const Vector3d& from) {
  const Vector3d d = ground(at(fk, f, leg.toe) - at(fk, f, leg.ankle), up);
  return std::atan2(up.dot(from.cross(d)), from.dot(d));
}

}  // namespace

TEST(FootLock, AFlatFootThatTheBlendTurnsKeepsItsHeading) {
  // Both the left ankle and toe planted on frames 5..24 while the input turns the foot about the
  // ankle by up to 20 degrees (a blend of feet facing different ways): with the ankle held, the
  // toe would sweep round it. The lock keeps the heading the foot had when it became flat, so
  // neither joint moves; after the stretch the turn fades out over the blend frames, and past
  // them the ankle's orientation is the input's again. The stream lock does the same.
  const Slide s = make_slide(40, 0, 1.0);
  const motion::Leg& leg = s.feet.legs[0];
  const Vector3d up = s.up.vector();
  const double height = s.original.skeleton.rest_extent();
  const double deg = std::numbers::pi / 180.0;
  const motion::Motion input =
      pivoting(s, 40, [&](int f) { return 20.0 * deg * std::clamp((f - 5) / 19.0, 0.0, 1.0); });
  Eigen::MatrixXd contacts = left_ankle_planted(s, 40, 5, 20);
  contacts.block(5, column_of(s.feet, leg.toe), 20, 1).setOnes();
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(input);
  const Vector3d toe0 = ground(at(fk0, 5, leg.toe), up);
  double toe_in = 0.0;
  for (int f = 5; f < 25; ++f)
    toe_in = std::max(toe_in, (ground(at(fk0, f, leg.toe), up) - toe0).norm());
  EXPECT_GT(toe_in, 0.02 * height);  // the sweep is there to see
  for (const bool stream : {false, true}) {
    const motion::Motion out = stream
                                   ? stream_locked(input, s.feet, contacts, s.up, 7, legs_only())
                                   : motion::foot_lock(input, s.feet, contacts, s.up, legs_only());
    const Eigen::MatrixXd fk = motion::forward_kinematics(out);
    const Vector3d ankle0 = ground(at(fk, 5, leg.ankle), up), toe = ground(at(fk, 5, leg.toe), up);
    double ankle_moved = 0.0, toe_moved = 0.0;
    for (int f = 5; f < 25; ++f) {
      ankle_moved = std::max(ankle_moved, (ground(at(fk, f, leg.ankle), up) - ankle0).norm());
      toe_moved = std::max(toe_moved, (ground(at(fk, f, leg.toe), up) - toe).norm());
    }
    std::cout << "[ figures  ] " << (stream ? "stream" : "whole take") << ": the toe swept "
              << toe_in / height << " skeleton heights in the input, " << toe_moved / height
              << " locked (ankle " << ankle_moved / height << ")\n";
    EXPECT_LT(toe_moved, 1e-6 * height) << (stream ? "stream" : "whole take");
    EXPECT_LT(ankle_moved, 1e-6 * height) << (stream ? "stream" : "whole take");
    // The fade: the turn eases back to the input's heading in small steps, and past the blend
    // frames (25..28) the ankle's global orientation is the input's.
    const Vector3d from = ground(at(fk0, 0, leg.toe) - at(fk0, 0, leg.ankle), up);
    for (int f = 25; f < 40; ++f) {
      const double gap =
          std::abs(foot_heading(fk, f, leg, up, from) - foot_heading(fk0, f, leg, up, from));
      const double before = std::abs(foot_heading(fk, f - 1, leg, up, from) -
                                     foot_heading(fk0, f - 1, leg, up, from));
      EXPECT_LE(gap, before + 1e-9) << "frame " << f;
      EXPECT_LT(before - gap, 8.0 * deg) << "frame " << f;
      if (f >= 29) {
        EXPECT_LT(global_rotation(out, f, leg.ankle)
                      .angularDistance(global_rotation(input, f, leg.ankle)),
                  1e-9)
            << "frame " << f;
      }
    }
  }
  // Turned further than 30 degrees, the held heading is dragged along beyond that, so the ankle
  // never twists further from the blend's: the foot's heading stays within 30 degrees of the
  // input's, and the toe moves only once it has turned that far.
  const motion::Motion far =
      pivoting(s, 40, [&](int f) { return 60.0 * deg * std::clamp((f - 5) / 19.0, 0.0, 1.0); });
  const Eigen::MatrixXd fkf = motion::forward_kinematics(far);
  const motion::Motion out = motion::foot_lock(far, s.feet, contacts, s.up, legs_only());
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  const Vector3d from = ground(at(fkf, 0, leg.toe) - at(fkf, 0, leg.ankle), up);
  const Vector3d toe = ground(at(fk, 5, leg.toe), up);
  for (int f = 5; f < 25; ++f) {
    const double gap = foot_heading(fkf, f, leg, up, from) - foot_heading(fk, f, leg, up, from);
    EXPECT_LE(std::abs(gap), 30.0 * deg + 1e-9) << "frame " << f;
    if (60.0 * (f - 5) / 19.0 < 30.0 - 1e-9) {
      EXPECT_LT((ground(at(fk, f, leg.toe), up) - toe).norm(), 1e-6 * height) << "frame " << f;
    }
  }
  EXPECT_NEAR(foot_heading(fkf, 24, leg, up, from) - foot_heading(fk, 24, leg, up, from),
              30.0 * deg, 1e-6);
}

TEST(FootLock, FramesWithEveryFootHigherThanTheOriginalHadThemAreBroughtDown) {
  // A stance top at the 70th percentile of the walk's frames' lowest foot points (of both legs):
  // every frame whose feet are all higher than that plus 1 % of the skeleton height has both
  // ankles lowered straight down by the excess, as far as the legs reach, so its lowest foot
  // comes down to that height; every other frame is left as it was, bit for bit; no foot is
  // ever raised. Nothing planted, no swing clearance, no ground: this pass alone. The same
  // frames from the stream, however chunked.
  const motion::Motion w = walk();
  const motion::UpAxis up = motion::guess_up_axis(w);
  const motion::Feet feet = cmu_feet(w.skeleton);
  const double height = w.skeleton.rest_extent();
  const std::vector<double> left = foot_bottom(w, feet.legs[0].ankle, up);
  const std::vector<double> right = foot_bottom(w, feet.legs[1].ankle, up);
  std::vector<double> lowest(left.size());
  for (size_t f = 0; f < left.size(); ++f) lowest[f] = std::min(left[f], right[f]);
  std::vector<double> sorted = lowest;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() * 7 / 10, sorted.end());
  motion::FootLockOptions o = legs_only();
  o.swing.stance_top = sorted[sorted.size() * 7 / 10];
  const double cap = o.swing.stance_top + 0.01 * height;
  const Eigen::MatrixXd none = Eigen::MatrixXd::Zero(w.frames(), 4);
  const motion::Motion out = motion::foot_lock(w, feet, none, up, o);
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(w), fk = motion::forward_kinematics(out);
  const std::vector<double> left_out = foot_bottom(out, feet.legs[0].ankle, up);
  const std::vector<double> right_out = foot_bottom(out, feet.legs[1].ankle, up);
  int above = 0, down = 0;
  for (int f = 0; f < w.frames(); ++f) {
    SCOPED_TRACE("frame " + std::to_string(f));
    EXPECT_LE(left_out[f], left[f] + 1e-9 * height);
    EXPECT_LE(right_out[f], right[f] + 1e-9 * height);
    if (lowest[f] <= cap) {
      for (const motion::Leg& leg : feet.legs)
        for (const int j : {leg.hip, leg.knee, leg.ankle})
          EXPECT_EQ(out.rotation(f, j).coeffs(), w.rotation(f, j).coeffs());
      continue;
    }
    ++above;
    const double now = std::min(left_out[f], right_out[f]);
    EXPECT_GE(now, cap - 1e-6 * height);  // never pushed below the cap
    if (now <= cap + 1e-6 * height) {
      ++down;
      continue;
    }
    // Not down to the cap: the leg of the lower foot went as far as it reaches (straight).
    const motion::Leg& leg = feet.legs[left[f] <= right[f] ? 0 : 1];
    const double reach = bone(fk0, f, leg.hip, leg.knee) + bone(fk0, f, leg.knee, leg.ankle);
    EXPECT_GT(bone(fk, f, leg.hip, leg.ankle), reach * (1.0 - 1e-6)) << leg.side;
  }
  std::cout << "[ figures  ] " << above << " of " << w.frames()
            << " frames had every foot above the stance top + 1 %; " << down
            << " brought down to it (the rest as far as the legs reach)\n";
  EXPECT_GT(above, w.frames() / 10);
  EXPECT_GT(down, 10);
  EXPECT_EQ(out.translations, w.translations);
  for (const int chunk : {1, 7, w.frames()}) {
    const motion::Motion s = stream_locked(w, feet, none, up, chunk, o);
    EXPECT_LT(largest_rotation_gap(s, out), 1e-12) << "chunks of " << chunk;
  }
}

TEST(FootLockStream, RejectsLoopsAndContactsOfTheWrongShape) {
  const motion::Motion original = walk();
  const motion::Feet feet = cmu_feet(original.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(original);
  motion::FootLockOptions o;
  o.loop = true;
  EXPECT_THROW(motion::FootLockStream(feet, up, o), std::invalid_argument);
  o.loop = false;
  o.blend_frames = -1;
  EXPECT_THROW(motion::FootLockStream(feet, up, o), std::invalid_argument);
  motion::FootLockStream lock(feet, up);
  EXPECT_THROW(lock.lock(slice(original, 0, 5), Eigen::MatrixXd::Zero(4, 4)),
               std::invalid_argument);
  EXPECT_EQ(lock.frames(), 0);
  const motion::Motion none = lock.lock(slice(original, 0, 5), Eigen::MatrixXd::Zero(5, 4));
  EXPECT_EQ(none.rotations.size(), slice(original, 0, 5).rotations.size());
  for (size_t i = 0; i < none.rotations.size(); ++i)
    EXPECT_EQ(none.rotations[i].coeffs(), original.rotations[i].coeffs());
}

TEST(RootCarrier, APlantedFootCarriesTheRootAndStaysStill) {
  // One pose, its root carried 2x the foot's lead over frames 5..24 while the left ankle's weight
  // is 1: the foot does not move relative to the root, so the root stops where the contact
  // starts (every pair of planted frames carries it fully, by no step), and stays after it: the
  // input's own steps are taken at the pace the feet set, and they took the root nowhere over the
  // contact (pace 0). Height and rotations are the input's.
  const Slide s = make_slide(30, 5, 19.0 / 2.0);
  const motion::Leg& leg = s.feet.legs[0];
  const double height = s.input.skeleton.rest_extent();
  const Vector3d up = s.up.vector();
  const Eigen::MatrixXd contacts = left_ankle_planted(s, 30, 5, 20);
  motion::RootCarrier carrier(s.feet, s.up);
  const motion::Motion out = carrier.carry(s.input, contacts);
  const Vector3d held = s.input.translation(5, 0);
  ASSERT_GT(ground(s.input.translation(24, 0) - held, up).norm(), 0.1 * height);
  for (int f = 0; f < 30; ++f) {
    const Vector3d want = f <= 5 ? s.input.translation(f, 0) : held;
    EXPECT_LT((out.translation(f, 0) - want).norm(), 1e-9 * height) << "frame " << f;
    EXPECT_EQ(out.translation(f, 0).dot(up), s.input.translation(f, 0).dot(up)) << "frame " << f;
    for (int j = 1; j < out.joints(); ++j)
      EXPECT_EQ(out.translation(f, j), s.input.translation(f, j)) << "frame " << f;
  }
  ASSERT_EQ(out.rotations.size(), s.input.rotations.size());
  for (size_t i = 0; i < out.rotations.size(); ++i)
    ASSERT_EQ(out.rotations[i].coeffs(), s.input.rotations[i].coeffs()) << "rotation " << i;
  // The planted ankle stands still through the contact: the IK has nothing left to do.
  const Eigen::MatrixXd fk = motion::forward_kinematics(out);
  for (int f = 6; f < 25; ++f) {
    EXPECT_LT(ground(at(fk, f, leg.ankle) - at(fk, 5, leg.ankle), up).norm(), 1e-9 * height)
        << "frame " << f;
  }
  // foot_lock carries the root first by default, and not when told not to.
  const motion::Motion locked = motion::foot_lock(s.input, s.feet, contacts, s.up);
  EXPECT_LT((locked.translations - out.translations).cwiseAbs().maxCoeff(), 1e-12 * height);
  motion::FootLockOptions fixed;
  fixed.carry_root = false;
  EXPECT_EQ(motion::foot_lock(s.input, s.feet, contacts, s.up, fixed).translations,
            s.input.translations);
}

TEST(RootCarrier, WeightsRampInAndTwoFeetCarryByTheirMean) {
  // Between carry_from (0.3) and carry_full (0.6) a leg carries by a smoothstep: the walk with
  // its left toe's weight 0.45 throughout is carried half by that toe, and half by its own step
  // at the pace (the running sums of the toe's steps and of the input's times 0.5, each frame
  // weighing 0.3): computed here from the input's joint positions.
  {
    const motion::Motion m = walk();
    const motion::Feet feet = cmu_feet(m.skeleton);
    const motion::UpAxis up = motion::guess_up_axis(m);
    const Vector3d u = up.vector();
    const int toe = feet.legs[0].toe;
    Eigen::MatrixXd contacts = Eigen::MatrixXd::Zero(m.frames(), 4);
    contacts.col(column_of(feet, toe)).setConstant(0.45);
    const motion::Motion half = motion::RootCarrier(feet, up).carry(m, contacts);
    const Eigen::MatrixXd fk = motion::forward_kinematics(m);
    double feet_sum = 0.0, own_sum = 0.0, worst = 0.0;
    for (int f = 1; f < m.frames(); ++f) {
      const Vector3d feet_step =
          -0.5 *
          ground((at(fk, f, toe) - at(fk, f, 0)) - (at(fk, f - 1, toe) - at(fk, f - 1, 0)), u);
      const Vector3d own = ground(m.translation(f, 0) - m.translation(f - 1, 0), u);
      feet_sum = 0.7 * feet_sum + 0.3 * feet_step.norm();
      own_sum = 0.7 * own_sum + 0.3 * 0.5 * own.norm();
      Vector3d want = feet_step + 0.5 * std::min(1.0, feet_sum / own_sum) * own;
      if (want.norm() > own.norm()) want *= own.norm() / want.norm();
      const Vector3d got = ground(half.translation(f, 0) - half.translation(f - 1, 0), u);
      worst = std::max(worst, (got - want).norm());
    }
    EXPECT_LT(worst, 1e-9 * m.skeleton.rest_extent());
  }
  // The walk with both feet's ankles planted throughout (each leg's toe lower, so the ankle
  // carries): each step is minus the mean of the two ankles' steps relative to the root, as
  // computed here from the input's own joint positions.
  const motion::Motion m = walk();
  const motion::Feet feet = cmu_feet(m.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(m);
  const Vector3d u = up.vector();
  Eigen::MatrixXd both = Eigen::MatrixXd::Zero(m.frames(), 4);
  for (const motion::Leg& leg : feet.legs) {
    both.col(column_of(feet, leg.ankle)).setOnes();
    both.col(column_of(feet, leg.toe)).setConstant(0.9);
  }
  // Where that is longer than the input's own step, it is shortened to its length (the root
  // is never carried faster than the blend moves it); the walk's feet do not both stand, so
  // some frames are.
  const motion::Motion out = motion::RootCarrier(feet, up).carry(m, both);
  const Eigen::MatrixXd fk = motion::forward_kinematics(m);
  double worst = 0.0;
  int shortened = 0;
  for (int f = 1; f < m.frames(); ++f) {
    Vector3d want = Vector3d::Zero();
    for (const motion::Leg& leg : feet.legs) {
      const Vector3d now = at(fk, f, leg.ankle) - at(fk, f, 0);
      const Vector3d before = at(fk, f - 1, leg.ankle) - at(fk, f - 1, 0);
      want -= 0.5 * ground(now - before, u);
    }
    const double own = ground(m.translation(f, 0) - m.translation(f - 1, 0), u).norm();
    if (want.norm() > own) want *= own / want.norm(), ++shortened;
    const Vector3d got = ground(out.translation(f, 0) - out.translation(f - 1, 0), u);
    worst = std::max(worst, (got - want).norm());
  }
  EXPECT_LT(worst, 1e-9 * m.skeleton.rest_extent());
  EXPECT_GT(shortened, 0);
  EXPECT_LT(shortened, m.frames() - 1);
  // Refused: a ramp that does not rise.
  motion::FootLockOptions flat;
  flat.carry_from = 0.6;
  flat.carry_full = 0.6;
  EXPECT_THROW(motion::RootCarrier(feet, up, flat), std::invalid_argument);
  EXPECT_THROW(motion::foot_lock(m, feet, both, up, flat), std::invalid_argument);
  EXPECT_THROW(motion::FootLockStream(feet, up, flat), std::invalid_argument);
}

TEST(FootLock, ASlowedWalkThatGlidesIsCarriedByItsSteps) {
  // What a blend that plays a walk's steps at half speed does: the poses advance half a frame per
  // frame, the root a whole frame's step (each patch moves it as the original did). Made here
  // from the real walk: its poses at half speed, its root at full speed. Locked without carrying
  // the root, the planted feet slide or are dragged after the gliding hips; carried, the root
  // travels as far as the slowed steps take it and the feet stay as still as the slowed walk's.
  const motion::Motion original = walk();
  motion::Motion slow = motion::resample(original, 2.0 * original.fps);
  slow.fps = original.fps;  // the same poses, each lasting twice as long
  const motion::Feet feet = cmu_feet(original.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(original);
  const Vector3d u = up.vector();
  motion::Motion glide = slow;
  const Vector3d start = slow.translation(0, 0);
  for (int f = 0; f < glide.frames(); ++f) {
    const Vector3d r = slow.translation(f, 0);
    const Vector3d g = start + 2.0 * ground(r - start, u) + (r - start).dot(u) * u;
    glide.translations.block<1, 3>(f, 0) = g.transpose();
  }
  const Eigen::MatrixXd fk = motion::forward_kinematics(slow);
  const Eigen::MatrixXd contacts =
      motion::detect_contacts(slow, fk, feet, up, motion::floor_height(fk, feet, up));
  motion::FootLockOptions fixed;
  fixed.carry_root = false;
  const motion::Motion dragged = motion::foot_lock(glide, feet, contacts, up, fixed);
  const motion::Motion carried = motion::foot_lock(glide, feet, contacts, up);
  auto skate = [&](const motion::Motion& m) {
    return motion::physical_quality(m, slow, feet, up, false).foot_skate_ratio;
  };
  auto travel = [&](const motion::Motion& m) {
    return ground(m.translation(m.frames() - 1, 0) - m.translation(0, 0), u).norm();
  };
  const double slow_travel = travel(slow);
  std::cout << "[ figures  ] gliding slowed walk, foot skate / the slowed walk's: unlocked "
            << skate(glide) << ", locked without carrying " << skate(dragged) << ", carried "
            << skate(carried) << "; travel / the slowed walk's: glide "
            << travel(glide) / slow_travel << ", carried " << travel(carried) / slow_travel << "\n";
  EXPECT_GT(skate(glide), 3.0);
  EXPECT_GT(skate(dragged), 1.2);  // past what issue 14 accepts
  EXPECT_LT(skate(carried), 1.0);
  EXPECT_NEAR(travel(glide) / slow_travel, 2.0, 1e-9);
  EXPECT_NEAR(travel(carried) / slow_travel, 1.0, 0.15);
  const motion::PhysicalQuality q = motion::physical_quality(carried, slow, feet, up, false);
  EXPECT_EQ(q.pops, 0);
  EXPECT_EQ(q.flips, 0);
}

TEST(RootCarrier, ChunkingGivesTheSameFrames) {
  // The walk's contacts blurred over 11 frames, carried in chunks of any size: the same frames
  // bit for bit as one call over the whole take.
  const motion::Motion original = walk();
  const motion::Feet feet = cmu_feet(original.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(original);
  const motion::Motion input = drifted(original, up);
  const int nf = input.frames();
  const Eigen::MatrixXd contacts = blurred_contacts(original, feet, up);
  const motion::Motion whole = motion::RootCarrier(feet, up).carry(input, contacts);
  EXPECT_GT((whole.translations - input.translations).cwiseAbs().maxCoeff(),
            0.01 * original.skeleton.rest_extent());
  for (const int chunk : {1, 7, 50}) {
    motion::RootCarrier carrier(feet, up);
    for (int at0 = 0; at0 < nf; at0 += chunk) {
      const int n = std::min(chunk, nf - at0);
      const motion::Motion part = carrier.carry(slice(input, at0, n), contacts.middleRows(at0, n));
      ASSERT_EQ(part.translations, whole.translations.middleRows(at0, n))
          << "chunks of " << chunk << " at " << at0;
    }
  }
}

TEST(RootCarrier, ARealWalkCarriedByItsOwnContactsTravelsAsItDid) {
  // Mocap feet slide a little even when planted; carried by its own detected contacts, the
  // bundled walk's root path is no longer than it was (no step is), within 10 % of it, and its
  // feet slide less.
  const motion::Motion m = walk();
  const motion::Feet feet = cmu_feet(m.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(m);
  const Vector3d u = up.vector();
  const Eigen::MatrixXd fk = motion::forward_kinematics(m);
  const Eigen::MatrixXd contacts =
      motion::detect_contacts(m, fk, feet, up, motion::floor_height(fk, feet, up));
  const motion::Motion out = motion::RootCarrier(feet, up).carry(m, contacts);
  double path = 0.0, carried = 0.0;
  for (int f = 1; f < m.frames(); ++f) {
    path += ground(m.translation(f, 0) - m.translation(f - 1, 0), u).norm();
    carried += ground(out.translation(f, 0) - out.translation(f - 1, 0), u).norm();
  }
  const motion::PhysicalQuality q = motion::physical_quality(out, m, feet, up, false);
  std::cout << "[ figures  ] the walk carried by its own contacts: root path " << carried / path
            << " of the original's, foot skate " << q.foot_skate_ratio << "x\n";
  EXPECT_LE(carried, path * (1.0 + 1e-12));
  EXPECT_GT(carried, 0.9 * path);
  EXPECT_LT(q.foot_skate_ratio, 1.0);
  EXPECT_EQ(q.pops, 0);
}

namespace {

/// smoothstep(x) on [0, 1], as the lock's fades.
double smooth(double x) { return x * x * (3.0 - 2.0 * x); }

/// A ground-plane unit vector (any one, perpendicular to up).
Vector3d ground_direction(const motion::UpAxis& up) {
  const Vector3d u = up.vector();
  return ground(std::abs(u.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY(), u).normalized();
}

/// The walk's planted-left-foot pose held still while its root travels a skeleton height a second
/// (a blend frozen in mid-step gliding over the floor), and the walk's floor.
struct Glide {
  motion::Motion original, input;
  motion::Feet feet;
  motion::UpAxis up;
  double floor = 0.0;
};

Glide make_glide(int frames) {
  Glide g;
  g.original = walk();
  g.up = motion::guess_up_axis(g.original);
  g.feet = cmu_feet(g.original.skeleton);
  const int pose = planted_frame(g.original, g.feet, g.up);
  const double height = g.original.skeleton.rest_extent();
  g.input = frozen(g.original, pose, frames, 0, ground_direction(g.up) * height / g.original.fps);
  const Eigen::MatrixXd fk = motion::forward_kinematics(g.original);
  g.floor = motion::floor_height(fk, g.feet, g.up);
  return g;
}

}  // namespace

TEST(GlideContacts, AFootThatRidesWithATravellingRootOnTheFloorIsPlanted) {
  // Every contact joint of the frozen pose that lies in the floor band gets 0 at the first frame
  // (no step yet), then smoothstep(k / 4) for the k-th frame of the glide: planted (>= 0.3) from
  // the second frame, fully from the fourth; a joint above the band keeps its vote.
  const Glide g = make_glide(20);
  const double height = g.input.skeleton.rest_extent();
  const Eigen::MatrixXd fk = motion::forward_kinematics(g.input);
  const std::vector<int> joints = g.feet.contact_joints();
  const Eigen::MatrixXd votes = Eigen::MatrixXd::Zero(20, static_cast<Eigen::Index>(joints.size()));
  const Eigen::MatrixXd raised =
      motion::GlideContacts(g.feet, g.up, g.floor, 4).raise(g.input, votes);
  int low = 0;
  for (size_t k = 0; k < joints.size(); ++k) {
    const bool in_band =
        at(fk, 0, joints[k]).dot(g.up.vector()) - g.floor <= motion::kContactBand * height;
    low += in_band ? 1 : 0;
    for (int f = 0; f < 20; ++f) {
      const double want = !in_band || f == 0 ? 0.0 : smooth(std::min(1.0, f / 4.0));
      EXPECT_DOUBLE_EQ(raised(f, static_cast<Eigen::Index>(k)), want)
          << "joint " << k << " frame " << f;
    }
  }
  EXPECT_GE(low, 1) << "the planted foot of the pose lies in the floor band";
  // A higher vote is kept; a root that does not travel is no glide.
  const Eigen::MatrixXd high = Eigen::MatrixXd::Constant(20, votes.cols(), 0.9);
  const Eigen::MatrixXd kept = motion::GlideContacts(g.feet, g.up, g.floor, 4).raise(g.input, high);
  EXPECT_EQ(kept.cwiseMax(high), kept);
  EXPECT_EQ(kept.bottomRows(10).minCoeff(), 0.9) << "joints above the band keep 0.9";
  EXPECT_EQ(kept.bottomRows(10).maxCoeff(), 1.0);
  const motion::Motion still =
      frozen(g.original, planted_frame(g.original, g.feet, g.up), 20, 0, Vector3d::Zero());
  EXPECT_EQ(motion::GlideContacts(g.feet, g.up, g.floor, 4).raise(still, votes), votes);
  // Causal: fed in chunks, the same weights.
  motion::GlideContacts chunked(g.feet, g.up, g.floor, 4);
  Eigen::MatrixXd parts(20, votes.cols());
  for (const auto& [first, count] : {std::pair{0, 3}, {3, 7}, {10, 10}})
    parts.middleRows(first, count) =
        chunked.raise(slice(g.input, first, count), votes.middleRows(first, count));
  EXPECT_EQ(parts, raised);
}

TEST(GlideContacts, ARealWalkHasNoGlides) {
  // Real steps move the foot under the body (a planted foot relative to the travelling root, a
  // swinging one faster still), so the bundled walk's own contacts are all but unchanged: of its
  // 688 frames x 4 contact joints, a handful of single frames are raised, and at most a frame or
  // two newly planted.
  const motion::Motion m = walk();
  const motion::Feet feet = cmu_feet(m.skeleton);
  const motion::UpAxis up = motion::guess_up_axis(m);
  const Eigen::MatrixXd fk = motion::forward_kinematics(m);
  const double floor = motion::floor_height(fk, feet, up);
  const Eigen::MatrixXd votes = motion::detect_contacts(m, fk, feet, up, floor);
  const Eigen::MatrixXd raised = motion::GlideContacts(feet, up, floor, 4).raise(m, votes);
  int changed = 0, planted = 0;
  for (Eigen::Index f = 0; f < votes.rows(); ++f) {
    for (Eigen::Index k = 0; k < votes.cols(); ++k) {
      const double v = std::isnan(votes(f, k)) ? 0.0 : votes(f, k);
      if (raised(f, k) == votes(f, k) || (std::isnan(raised(f, k)) && std::isnan(votes(f, k))))
        continue;
      ++changed;
      if (raised(f, k) >= 0.3 && v < 0.3) ++planted;
    }
  }
  std::cout << "[ figures  ] the walk's own contacts: " << changed << " of " << votes.size()
            << " raised, " << planted << " newly planted\n";
  EXPECT_LE(changed, votes.size() / 200);
  EXPECT_LE(planted, 2);
}

TEST(FootLock, ABlendFrozenInMidStepStandsInsteadOfGliding) {
  // The frozen pose travelling a skeleton height a second with no vote on any foot: without the
  // glide the lock leaves it sliding at the root's speed; with it (the default, given the swing
  // clearance, which has the floor) the foot in the band is planted from the second frame and the
  // root stops with it within the ramp, the planted ankle still from then on.
  const Glide g = make_glide(40);
  const double height = g.input.skeleton.rest_extent();
  const Vector3d u = g.up.vector();
  const Eigen::MatrixXd fk0 = motion::forward_kinematics(g.original);
  motion::FootLockOptions o;
  o.swing = motion::swing_clearance(g.original, fk0, g.feet, g.up, g.floor);
  ASSERT_FALSE(o.swing.empty());
  const Eigen::MatrixXd votes = Eigen::MatrixXd::Zero(40, 4);
  auto travel = [&](const motion::Motion& m) {
    return ground(m.translation(39, 0) - m.translation(0, 0), u).norm();
  };
  const double input_travel = travel(g.input);
  ASSERT_NEAR(input_travel, 39.0 * height / g.input.fps, 1e-9 * height);
  motion::FootLockOptions off = o;
  off.glide = false;
  const motion::Motion slid = motion::foot_lock(g.input, g.feet, votes, g.up, off);
  EXPECT_NEAR(travel(slid), input_travel, 1e-9 * height);
  const motion::Motion stood = motion::foot_lock(g.input, g.feet, votes, g.up, o);
  std::cout << "[ figures  ] a frozen pose gliding 1 height a second: the root travels "
            << travel(stood) / input_travel << " of the glide's path with the glide planted\n";
  EXPECT_LT(travel(stood), 4.0 * height / g.input.fps);
  const Eigen::MatrixXd fk = motion::forward_kinematics(stood);
  const int ankle = g.feet.legs[0].ankle;
  for (int f = 5; f < 40; ++f) {
    EXPECT_LT(ground(at(fk, f, ankle) - at(fk, 4, ankle), u).norm(), 1e-6 * height) << f;
  }
  // The stream lock, chunk by chunk, plants it too.
  motion::FootLockStream stream(g.feet, g.up, o);
  const motion::Motion a = stream.lock(slice(g.input, 0, 13), votes.topRows(13));
  const motion::Motion b = stream.lock(slice(g.input, 13, 27), votes.bottomRows(27));
  EXPECT_LT(ground(b.translation(26, 0) - a.translation(0, 0), u).norm(),
            4.0 * height / g.input.fps);
}
