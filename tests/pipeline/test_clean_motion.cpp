// Motion that looks right when played (ALGORITHM.md §1 and §7): one real clip of each skeleton
// family aligned to each control kind, with and without a loop: no flips, root and lowest joint
// within the original's height range ± 2 % of the skeleton height, no pops, and the foot lock
// lowering the foot skate (within 1.2x the original's on the CMU/cgspeed clip). Under the first
// feature convention (world-frame root displacement, global root rotation) these clips floated up
// to 0.48 of their height, flipped 95-180 degrees in single frames and slid their feet 1.25-4.6x
// (the measurements).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>

#include "clean_motion_cases.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/foot_lock.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {

// What each family meets today (the rest is measured by bench_clean_motion and listed in the
// closing note of the issue): `no_pops` without the lock and `no_pops_locked` with it (the
// bundled climb's landing x the motion control: the lock moves the swinging foot enough to
// take one frame the speed limit held at 1.2x past 1.5x), `lock_helps` (the lock lowers the skate
// in every case) and `skate_within` (the locked output within 1.2x the original's foot skate).
struct Expect {
  bool no_pops = true;
  bool no_pops_locked = true;  ///< nor with the lock
  bool lock_helps = true;
  bool skate_within = true;
};

// The most the locked output raises a contact joint above the unlocked one, in skeleton heights.
double largest_raise(const pipeline::PreparedOriginal& original, const motion::Motion& free,
                     const motion::Motion& locked) {
  const Eigen::MatrixXd a = motion::forward_kinematics(free),
                        b = motion::forward_kinematics(locked);
  const Eigen::Vector3d up = original.layout.up.vector();
  double worst = 0.0;
  for (const int j : original.feet.contact_joints()) {
    for (Eigen::Index f = 0; f < a.rows(); ++f) {
      const double raise = (b.block<1, 3>(f, 3 * j) - a.block<1, 3>(f, 3 * j)).dot(up.transpose());
      worst = std::max(worst, raise);
    }
  }
  return worst / original.motion.skeleton.rest_extent();
}

// How far the blend puts a foot's lowest point below the original's ground (the lowest its feet
// reach), in skeleton heights: what the lock's ground pass lifts a foot by.
double deepest_sink(const pipeline::PreparedOriginal& original, const motion::Motion& free) {
  if (!std::isfinite(original.swing.ground)) return 0.0;
  const Eigen::MatrixXd fk = motion::forward_kinematics(free);
  double worst = 0.0;
  for (const motion::Leg& leg : original.feet.legs) {
    const std::vector<int> foot = motion::foot_joints(free.skeleton, leg);
    for (int f = 0; f < free.frames(); ++f) {
      worst = std::max(worst, original.swing.ground -
                                  motion::lowest_point(free, fk, f, foot, original.layout.up));
    }
  }
  return worst / original.motion.skeleton.rest_extent();
}

// The highest swing clearance of the original, in skeleton heights (what the lock may lift a
// moving foot to).
double clearance(const pipeline::PreparedOriginal& original) {
  double h = 0.0;
  for (const double c : original.swing.height) h = std::max(h, c);
  return h / original.motion.skeleton.rest_extent();
}

void expect_clean(const std::filesystem::path& clip, const Expect& e) {
  pipeline::RunOptions base;
  base.align.stages =
      3;  // a shorter schedule than the default, for CI's time; the properties hold for both
  base.align.rounds = 8;
  const pipeline::PreparedOriginal original =
      pipeline::prepare_original(io::read_bvh(clip.string()), base, clip.string());
  ASSERT_TRUE(original.feet.found()) << original.feet.how;
  for (const clean_motion::Control& c : clean_motion::controls(base, test::shared_data())) {
    for (const bool loop : {false, true}) {
      SCOPED_TRACE(clip.filename().string() + " x " + c.name + (loop ? " loop" : ""));
      pipeline::RunOptions o = base;
      o.align.loop = loop;
      o.foot_lock = false;
      const pipeline::Outcome free = pipeline::run_alignment(original, c.control, o);
      o.foot_lock = true;
      const pipeline::Outcome locked = pipeline::run_alignment(original, c.control, o);
      ASSERT_TRUE(free.ok() && locked.ok()) << free.result.message << locked.result.message;
      // The blend itself: no pops, no flips, neither floating nor sinking.
      const motion::PhysicalQuality& p = free.physical;
      if (e.no_pops) {
        EXPECT_EQ(p.pops, 0);
      }
      EXPECT_EQ(p.flips, 0);
      EXPECT_LE(p.root_height_outside, 0.02);
      EXPECT_LE(p.lowest_height_outside, 0.02);
      EXPECT_LE(free.blend.worst_blend_degrees, 180.0);
      EXPECT_GE(free.blend.worst_blend_degrees, 0.0);
      // The lock moves legs only: the root keeps its height and nothing turns over.
      const motion::PhysicalQuality& q = locked.physical;
      EXPECT_EQ(q.flips, 0);
      if (e.no_pops_locked) {
        EXPECT_EQ(q.pops, 0) << "the lock must not add pops";
      }
      EXPECT_LE(q.root_height_outside, 0.02);
      EXPECT_LE(q.lowest_height_outside, 0.02) << "the lock must not lift the feet off the floor";
      // Nor one foot while the other stands: no foot joint is raised above the blend's by more
      // than the lock's lift bound plus the swing clearance, plus what the ground pass lifts a
      // foot the blend put below the original's ground by (holding a spot the leg could not
      // reach raised 002_01's feet by up to 0.18 heights on 192 of 360 frames of a sine; the
      // lowest joint, the other foot, stayed on the floor, and the raised foot counted as not in
      // contact, so its skate looked low).
      EXPECT_LE(largest_raise(original, free.output, locked.output),
                motion::FootLockOptions{}.lift + clearance(original) +
                    deepest_sink(original, free.output) + 1e-9);
      if (e.lock_helps) {
        EXPECT_LT(q.foot_skate, p.foot_skate) << "the lock must lower the skate";
      }
      if (e.skate_within) {
        EXPECT_LE(q.foot_skate_ratio, 1.2)
            << "output " << q.foot_skate << ", original " << q.original_foot_skate;
      }
    }
  }
}

// One clip of ../shared/data/motion (`family`/`name`.bvh) on the 20 s circle with
// bench_clean_motion --quick's schedule; empty when the data is not there.
struct QuickCircle {
  pipeline::RunOptions options;
  pipeline::PreparedOriginal original;
  clean_motion::Control circle;
};

std::optional<QuickCircle> quick_circle(const std::string& family, const std::string& name,
                                        bool loop) {
  const auto clip = test::shared_data() / "motion" / family / (name + ".bvh");
  if (!std::filesystem::exists(clip)) return std::nullopt;
  QuickCircle q;
  q.options.align.stages = 2;
  q.options.align.rounds = 6;
  q.options.align.loop = loop;
  q.original = pipeline::prepare_original(io::read_bvh(clip.string()), q.options, name);
  q.circle = clean_motion::controls(q.options, test::shared_data())[0];
  return q;
}

}  // namespace

TEST(CleanMotion, CmuCgspeed) {
  const auto clip = test::shared_data() / "motion" / "cmu_mb" / "01_01.bvh";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "../shared/data not present";
  // Within 1.2x of the original's skate on every control (before the swing lift was faded over 2
  // frames beside each contact instead of 5, the circle and the labels were at 1.2-1.6x: toes
  // sliding along the floor as a foot lifted off or came down).
  expect_clean(clip, {.no_pops = true, .lock_helps = true, .skate_within = true});
}

TEST(CleanMotion, CharacterCreator) {
  const auto clip = test::shared_data() / "motion" / "cmu_cc" / "002_01.bvh";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "../shared/data not present";
  expect_clean(clip, {.no_pops = true, .lock_helps = false, .skate_within = true});
}

TEST(CleanMotion, SecondLife) {
  const auto clip = test::shared_data() / "motion" / "cmu_sl" / "60_10_scaled.bvh";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "../shared/data not present";
  expect_clean(clip, {.no_pops = true, .lock_helps = true, .skate_within = true});
}

TEST(CleanMotion, BundledWalk) {
  expect_clean(
      test::repo_data() / "cmu_01_03_30fps_12s.bvh",
      {.no_pops = true, .no_pops_locked = false, .lock_helps = false, .skate_within = true});
}

// The foot lock is what removes the skate (the blend causes it): off, the same alignment slides.
TEST(CleanMotion, FootLockRemovesTheSkate) {
  pipeline::RunOptions o;
  o.align.stages = 3;
  o.align.rounds = 8;
  const auto clip = test::shared_data() / "motion" / "cmu_mb" / "01_01.bvh";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "../shared/data not present";
  const pipeline::PreparedOriginal original =
      pipeline::prepare_original(io::read_bvh(clip.string()), o, "01_01");
  const clean_motion::Control sine = clean_motion::controls(o, test::shared_data())[1];
  o.foot_lock = false;
  const pipeline::Outcome loose = pipeline::run_alignment(original, sine.control, o);
  o.foot_lock = true;
  const pipeline::Outcome locked = pipeline::run_alignment(original, sine.control, o);
  ASSERT_TRUE(loose.ok() && locked.ok());
  EXPECT_LT(locked.physical.foot_skate, loose.physical.foot_skate);
  EXPECT_LE(locked.physical.foot_skate_ratio, 1.2);
  // The output's contacts come from the plan's vote: some frames planted, not all.
  ASSERT_EQ(locked.contacts.rows(), sine.control.frames());
  const double planted = (locked.contacts.array() >= 0.5).cast<double>().mean();
  EXPECT_GT(planted, 0.1);
  EXPECT_LT(planted, 0.95);
}

// The paper's largest case (CMU 01_01's first 19.8 s to 48 s of music, as bench_align and the
// README run it, default options): a mostly standing output whose blended root drifts over
// contacts of several seconds. Holding each contact's spot however far the hip went stretched
// both legs out behind and lifted both feet to 0.28 skeleton heights above the original's range
// on 516 of its 1441 frames; the spot now follows where the leg cannot reach it.
TEST(CleanMotion, FeetStayOnTheFloorUnderADriftingRoot) {
  const auto clip = test::shared_data() / "motion" / "cmu_mb" / "01_01.bvh";
  const auto music = test::shared_data() / "audio" / "music" / "solarwolf_h2.ogg";
  if (!std::filesystem::exists(clip) || !std::filesystem::exists(music))
    GTEST_SKIP() << "../shared/data not present";
  pipeline::RunOptions o;
  o.range = pipeline::SecondsRange{0.0, 19.8};
  o.control_range = pipeline::SecondsRange{0.0, 48.0};
  const pipeline::PreparedOriginal original =
      pipeline::prepare_original(io::read_bvh(clip.string()), o, "01_01");
  const pipeline::PreparedControl control = pipeline::prepare_control(music.string(), o);
  const pipeline::Outcome out = pipeline::run_alignment(original, control, o);
  ASSERT_TRUE(out.ok()) << out.result.message;
  std::cout << "[ figures  ] lowest joint outside the range " << out.physical.lowest_height_outside
            << ", foot skate " << out.physical.foot_skate_ratio << "x the original's\n";
  EXPECT_LE(out.physical.lowest_height_outside, 0.02);
  EXPECT_LE(out.physical.root_height_outside, 0.02);
  EXPECT_LE(out.physical.foot_skate_ratio, 1.2);
  EXPECT_EQ(out.physical.pops, 0);
  EXPECT_EQ(out.physical.flips, 0);
}

// The swing clearance: blended swings skim the floor (the Character Creator walk's moving feet
// 2.0 % of its height above the floor, the original's 3.0 %), and lifting them back cuts this
// walk's foot skate. With the root as blended (carry_root off) the lock alone leaves 4.0x the
// original's; carrying the root by the planted feet takes that to about 1.1x (this walk is played
// at about half its pace, and glided over its feet); the swing clearance then to about 0.2x.
TEST(CleanMotion, SwingClearanceKeepsBlendedFeetOffTheFloor) {
  const auto clip = test::shared_data() / "motion" / "cmu_cc" / "002_01.bvh";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "../shared/data not present";
  const pipeline::RunOptions o;  // the default schedule: this clip is 86 frames
  pipeline::PreparedOriginal original =
      pipeline::prepare_original(io::read_bvh(clip.string()), o, "002_01");
  ASSERT_FALSE(original.swing.empty());
  const clean_motion::Control sine = clean_motion::controls(o, test::shared_data())[1];
  const pipeline::Outcome lifted = pipeline::run_alignment(original, sine.control, o);
  original.swing = {};
  const pipeline::Outcome locked = pipeline::run_alignment(original, sine.control, o);
  pipeline::RunOptions blended = o;
  blended.carry_root = false;
  const pipeline::Outcome glided = pipeline::run_alignment(original, sine.control, blended);
  ASSERT_TRUE(lifted.ok() && locked.ok() && glided.ok());
  std::cout << "[ figures  ] 002_01 x sine: foot skate " << glided.physical.foot_skate_ratio
            << "x the original's with the lock alone and the root as blended, "
            << locked.physical.foot_skate_ratio << "x with the root carried, "
            << lifted.physical.foot_skate_ratio << "x with the swing clearance too\n";
  EXPECT_GT(glided.physical.foot_skate_ratio, 2.0);
  EXPECT_LT(locked.physical.foot_skate_ratio, 0.5 * glided.physical.foot_skate_ratio);
  EXPECT_LT(lifted.physical.foot_skate_ratio, 0.5 * locked.physical.foot_skate_ratio);
  EXPECT_EQ(lifted.physical.pops, 0);
  EXPECT_EQ(lifted.physical.flips, 0);
  EXPECT_LE(lifted.physical.lowest_height_outside, 0.02);
}

// Glides: a constant label asks for patches that are all alike, and the plan spreads each of its
// rows over the phases of the run/jog 002_03, so the blended pose freezes in mid-step while the
// root still travels at the run's speed; the vote, split between the phases, planted no foot, and
// the character slid over the floor for 3 s at a time (1.5x the original's foot skate, 1.5 skeleton
// heights a second). A foot that stays on the floor and still under a travelling root is now
// planted (plant_glides, motion::GlideContacts), so the frozen pose stands, and the root travels
// only while the blend steps.
TEST(CleanMotion, ABlendFrozenInMidStepStandsInsteadOfGliding) {
  const auto clip = test::shared_data() / "motion" / "cmu_cc" / "002_03.bvh";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "../shared/data not present";
  const pipeline::RunOptions o;  // the default schedule: this clip is 86 frames
  const pipeline::PreparedOriginal original =
      pipeline::prepare_original(io::read_bvh(clip.string()), o, "002_03");
  const clean_motion::Control labels = clean_motion::controls(o, test::shared_data())[2];
  ASSERT_EQ(labels.name, "labels");
  pipeline::RunOptions off = o;
  off.plant_glides = false;
  const pipeline::Outcome stood = pipeline::run_alignment(original, labels.control, o);
  const pipeline::Outcome slid = pipeline::run_alignment(original, labels.control, off);
  ASSERT_TRUE(stood.ok() && slid.ok());
  // How far the root travels over the floor, skeleton heights a second. (The foot skate alone does
  // not show the glide: the swing clearance lifts feet that move this fast to just above the
  // contact band, so the frozen pose slides a few centimetres above the floor instead.)
  auto travel = [&](const motion::Motion& m) {
    const Eigen::Vector3d u = original.layout.up.vector();
    double path = 0.0;
    for (int f = 1; f < m.frames(); ++f) {
      const Eigen::Vector3d d = m.translation(f, 0) - m.translation(f - 1, 0);
      path += (d - d.dot(u) * u).norm();
    }
    return path / m.skeleton.rest_extent() / (static_cast<double>(m.frames() - 1) / m.fps);
  };
  std::cout << "[ figures  ] 002_03 x labels: the root travels " << travel(slid.output)
            << " skeleton heights a second with the glides as blended, " << travel(stood.output)
            << " with them planted (the original " << travel(original.motion) << "); foot skate "
            << slid.physical.foot_skate_ratio << "x and " << stood.physical.foot_skate_ratio
            << "x the original's\n";
  EXPECT_LT(travel(stood.output), 0.5 * travel(slid.output));
  EXPECT_LE(stood.physical.foot_skate_ratio, 0.5);
  EXPECT_EQ(stood.physical.pops, 0);
  EXPECT_EQ(stood.physical.flips, 0);
  EXPECT_LE(stood.physical.lowest_height_outside, 0.02);
  EXPECT_LE(stood.physical.root_height_outside, 0.02);
}

// The ground: a blend of poses can put a foot through the floor further than any frame of the
// original did. A kick of the Character Creator library (005_09: one leg swung up to 1.2 skeleton
// heights) on the 20 s circle sinks the toes of the standing leg 0.09 heights below the lowest the
// original's feet reach; the lock lifts every foot that passes below that ground back onto it.
TEST(CleanMotion, FeetDoNotSinkBelowTheOriginalsGround) {
  std::optional<QuickCircle> q = quick_circle("cmu_cc_library", "005_09", false);
  if (!q) GTEST_SKIP() << "../shared/data not present";
  const pipeline::RunOptions& o = q->options;
  pipeline::PreparedOriginal& original = q->original;
  const clean_motion::Control& circle = q->circle;
  ASSERT_TRUE(std::isfinite(original.swing.ground));
  const pipeline::Outcome grounded = pipeline::run_alignment(original, circle.control, o);
  original.swing.ground = -std::numeric_limits<double>::infinity();
  const pipeline::Outcome sunk = pipeline::run_alignment(original, circle.control, o);
  ASSERT_TRUE(grounded.ok() && sunk.ok());
  std::cout << "[ figures  ] 005_09 x circle: lowest joint " << sunk.physical.lowest_height_outside
            << " heights outside the original's range without the ground, "
            << grounded.physical.lowest_height_outside << " with it\n";
  EXPECT_GT(sunk.physical.lowest_height_outside, 0.05);
  EXPECT_LE(grounded.physical.lowest_height_outside, 0.02);
  EXPECT_LE(grounded.physical.pops, sunk.physical.pops);  // (this blend has 2, the lift none)
  EXPECT_EQ(grounded.physical.flips, 0);
}

// A loop whose foot stays planted on every frame while the character travels and turns (the
// Character Creator punches 002_05 on the circle: the root goes 9 units and turns 71 degrees over
// the loop, the left foot planted throughout). One spot held all round put the foot 0.23 heights
// from where the next round's carried first frame has it: a pop at the seam. The spot now slides
// evenly over the loop instead. On the default schedule: a circle's distances are the same under
// any shift in time, so its many equally good plans make the --quick schedule's output follow the
// rounding (with AVX-512 its skate here went 0.78 -> 1.36x the original's; the default's 0.58x).
TEST(CleanMotion, AFootPlantedThroughALoopDoesNotPopAtTheSeam) {
  std::optional<QuickCircle> q = quick_circle("cmu_cc", "002_05", true);
  if (!q) GTEST_SKIP() << "../shared/data not present";
  q->options.align.stages = pipeline::RunOptions{}.align.stages;
  q->options.align.rounds = pipeline::RunOptions{}.align.rounds;
  const pipeline::PreparedOriginal& original = q->original;
  const pipeline::Outcome locked = pipeline::run_alignment(original, q->circle.control, q->options);
  ASSERT_TRUE(locked.ok()) << locked.result.message;
  // the case is what it says: some foot planted on every frame of the loop
  const std::vector<int> joints = original.feet.contact_joints();
  bool throughout = false;
  for (const motion::Leg& leg : original.feet.legs) {
    bool all = true;
    for (int f = 0; all && f < locked.contacts.rows(); ++f) {
      double w = 0.0;
      for (size_t c = 0; c < joints.size(); ++c) {
        if (joints[c] == leg.ankle || joints[c] == leg.toe)
          w = std::max(w, locked.contacts(f, static_cast<Eigen::Index>(c)));
      }
      all = w >= motion::FootLockOptions{}.threshold;
    }
    throughout = throughout || all;
  }
  EXPECT_TRUE(throughout);
  EXPECT_EQ(locked.physical.pops, 0);
  EXPECT_LE(locked.physical.foot_skate_ratio, 1.2);
}

// A blend that sweeps through the original's poses faster than they were taken plays as a jerk.
// Under the pose speed limit (RunOptions::speed_limit, 1.2x) the pose falls behind and catches
// up: no pops. The case is CC 005_06 x the circle with a loop (7 pops without the limit, 24
// frames behind the blend with it). It was 002_10 until the solver's pass changed its rounding
// (docs/speed.md step 31): that blend then had no pop left to remove.
TEST(CleanMotion, TheSpeedLimitRemovesPopsFromAFastBlend) {
  std::optional<QuickCircle> q = quick_circle("cmu_cc_library", "005_06", true);
  if (!q) GTEST_SKIP() << "../shared/data not present";
  pipeline::RunOptions& o = q->options;
  const pipeline::PreparedOriginal& original = q->original;
  const clean_motion::Control& circle = q->circle;
  const pipeline::Outcome limited = pipeline::run_alignment(original, circle.control, o);
  o.speed_limit = 0.0;
  const pipeline::Outcome free = pipeline::run_alignment(original, circle.control, o);
  ASSERT_TRUE(limited.ok() && free.ok());
  std::cout << "[ figures  ] 005_06 x circle loop: " << free.physical.pops
            << " pops without the speed limit, " << limited.physical.pops << " with it ("
            << limited.limited_frames << " frames behind the blend)\n";
  EXPECT_GE(free.physical.pops, 1);  // 7 here
  EXPECT_EQ(free.limited_frames, 0);
  EXPECT_EQ(limited.physical.pops, 0);
  EXPECT_GT(limited.limited_frames, 0);
  EXPECT_LT(limited.limited_frames, limited.output.frames() / 4);  // a few frames per sweep
  EXPECT_EQ(limited.physical.flips, 0);
}

TEST(CleanMotion, ARunWhosePlantedFeetStandAboveItsFloorIsLockedToo) {
  // CMU 02_03 (run/jog, Character Creator): its planted feet stand above the 3 % band, so the
  // band alone found no contacts, the lock held nothing and the output glided: foot skate 1.98x
  // the original's on this sine (bench_clean_motion --quick, 2.0-2.5x on every control).
  std::optional<QuickCircle> q = quick_circle("cmu_cc", "002_03", false);
  if (!q) GTEST_SKIP() << "../shared/data not present";
  const clean_motion::Control sine = clean_motion::controls(q->options, test::shared_data())[1];
  ASSERT_EQ(sine.name, "sine 12 s");
  EXPECT_GT(q->original.contacts.sum(), 8.0);
  const pipeline::Outcome locked = pipeline::run_alignment(q->original, sine.control, q->options);
  q->options.foot_lock = false;
  const pipeline::Outcome free = pipeline::run_alignment(q->original, sine.control, q->options);
  ASSERT_TRUE(locked.ok() && free.ok());
  std::cout << "002_03 x sine: foot skate " << locked.physical.foot_skate_ratio << "x locked, "
            << free.physical.foot_skate_ratio << "x unlocked\n";
  EXPECT_LE(locked.physical.foot_skate_ratio, 1.2);
  EXPECT_LT(locked.physical.foot_skate_ratio, 0.5 * free.physical.foot_skate_ratio);
  EXPECT_EQ(locked.physical.pops, 0);
  EXPECT_EQ(locked.physical.flips, 0);
}
