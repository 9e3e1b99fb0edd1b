// The pose speed limit (motion/pose_speed.hpp) on the real bundled CMU clip: a motion within the
// limit passes bit for bit, a cut from one part of the clip to another is spread over frames that
// stay within the limit and then follows the input again, the stream form equals the offline one,
// and a loop's seam is limited as playback carries it.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "mamm/motion/pose_speed.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {

motion::Motion bundled() {
  return io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
}

// Frames [a, a + n) of `m` followed by frames [b, b + n) turned by `degrees` about up: the pose
// cuts from one part of the clip to another at frame n (a blend crossing to a part that faces
// elsewhere), the root's translation continuing from where the first part ended.
motion::Motion cut(const motion::Motion& m, int a, int b, int n, double degrees = 0.0) {
  motion::Motion out = m;
  out.resize(2 * n);
  const int nj = m.joints();
  for (int k = 0; k < 2 * n; ++k) {
    const int src = k < n ? a + k : b + (k - n);
    out.translations.row(k) = m.translations.row(src);
    for (int j = 0; j < nj; ++j) out.rotation(k, j) = m.rotation(src, j);
  }
  const Eigen::Vector3d shift = m.translation(a + n - 1, 0) - m.translation(b, 0) +
                                (m.translation(a + n - 1, 0) - m.translation(a + n - 2, 0));
  const Eigen::Vector3d up = motion::guess_up_axis(m).vector();
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(degrees * 3.14159265358979 / 180.0, up));
  for (int k = n; k < 2 * n; ++k) {
    out.translations.block<1, 3>(k, 0) += shift.transpose();
    out.rotation(k, 0) = turn * out.rotation(k, 0);
  }
  return out;
}

bool same_pose(const motion::Motion& a, int fa, const motion::Motion& b, int fb) {
  for (int j = 0; j < a.joints(); ++j) {
    if (a.rotation(fa, j).coeffs() != b.rotation(fb, j).coeffs()) return false;
  }
  return a.translations.row(fa) == b.translations.row(fb);
}

// a and b have the same translations but for the root's height (component `up` of joint 0's).
bool same_but_root_height(const motion::Motion& a, const motion::Motion& b, int up) {
  Eigen::MatrixXd x = a.translations, y = b.translations;
  x.col(up).setZero();
  y.col(up).setZero();
  return x == y;
}

double largest_step_of(const motion::Motion& m) {
  return motion::largest_mean_step(motion::forward_kinematics(m));
}

}  // namespace

TEST(PoseSpeed, LargestMeanStepSkipsClipBoundaries) {
  const motion::Motion m = cut(bundled(), 100, 400, 40, 90.0);
  const Eigen::MatrixXd fk = motion::forward_kinematics(m);
  const double all = motion::largest_mean_step(fk);
  EXPECT_DOUBLE_EQ(all, motion::mean_joint_step(fk, 39, 40));  // the cut is the largest step
  EXPECT_LT(motion::largest_mean_step(fk, {0, 40}), 0.5 * all);
}

TEST(PoseSpeed, AMotionWithinTheLimitIsUnchanged) {
  const motion::Motion m = bundled();
  const motion::UpAxis up = motion::guess_up_axis(m);
  const double largest = largest_step_of(m);
  const motion::PoseSpeedResult r = motion::limit_pose_speed(m, 1.2 * largest, up, false);
  EXPECT_EQ(r.limited_frames, 0);
  for (int f = 0; f < m.frames(); ++f) ASSERT_TRUE(same_pose(r.motion, f, m, f)) << f;
  // 0 turns the limit off, whatever the motion
  const motion::Motion jumpy = cut(m, 100, 400, 40, 90.0);
  const motion::PoseSpeedResult off = motion::limit_pose_speed(jumpy, 0.0, up, false);
  EXPECT_EQ(off.limited_frames, 0);
  for (int f = 0; f < jumpy.frames(); ++f) ASSERT_TRUE(same_pose(off.motion, f, jumpy, f));
}

TEST(PoseSpeed, ACutIsSpreadOverFramesWithinTheLimitAndThePoseCatchesUp) {
  const motion::Motion m = bundled();
  const motion::UpAxis up = motion::guess_up_axis(m);
  const motion::Feet feet = motion::find_feet(m.skeleton, up);
  const motion::Motion jumpy = cut(m, 100, 400, 60, 90.0);
  const Eigen::MatrixXd fk_in = motion::forward_kinematics(jumpy);
  const double limit = 1.2 * motion::largest_mean_step(fk_in, {0, 60});  // all but the cut
  ASSERT_GT(motion::mean_joint_step(fk_in, 59, 60), 2.0 * limit);        // a real cut
  // the two parts, as the original
  motion::Motion parts = jumpy;
  EXPECT_GE(motion::physical_quality(jumpy, parts, feet, up, false, {0, 60}).pops, 1);

  const motion::PoseSpeedResult r = motion::limit_pose_speed(jumpy, limit, up, false);
  const Eigen::MatrixXd fk = motion::forward_kinematics(r.motion);
  for (int f = 1; f < r.motion.frames(); ++f)
    EXPECT_LE(motion::mean_joint_step(fk, f - 1, f), limit * (1.0 + 1e-9)) << f;
  EXPECT_GE(r.limited_frames, 2);   // spread over several frames
  EXPECT_LE(r.limited_frames, 30);  // and caught up within the second part
  for (int f = 0; f < 60; ++f) EXPECT_TRUE(same_pose(r.motion, f, jumpy, f)) << f;
  EXPECT_TRUE(same_pose(r.motion, 119, jumpy, 119));  // back on the input
  // the translations are the input's on every frame; only the rotations and the root's height lag
  EXPECT_TRUE(same_but_root_height(r.motion, jumpy, up.axis));
  EXPECT_EQ(motion::physical_quality(r.motion, parts, feet, up, false, {0, 60}).pops, 0);
}

TEST(PoseSpeed, TheStreamFormEqualsTheOfflineOne) {
  const motion::Motion m = bundled();
  const motion::UpAxis up = motion::guess_up_axis(m);
  const motion::Motion jumpy = cut(m, 100, 400, 60, 90.0);
  const double limit = 1.2 * motion::largest_mean_step(motion::forward_kinematics(jumpy), {0, 60});
  const motion::PoseSpeedResult offline = motion::limit_pose_speed(jumpy, limit, up, false);
  motion::Motion streamed = jumpy;
  motion::PoseSpeedLimiter limiter(limit, up);
  int limited = 0;
  for (int f = 0; f < streamed.frames(); ++f) limited += limiter.next(streamed, f) ? 1 : 0;
  EXPECT_EQ(limited, offline.limited_frames);
  for (int f = 0; f < jumpy.frames(); ++f)
    ASSERT_TRUE(same_pose(streamed, f, offline.motion, f)) << f;
}

TEST(PoseSpeed, ALoopsSeamIsLimitedAsPlaybackCarriesIt) {
  const motion::Motion m = bundled();
  const motion::UpAxis up = motion::guess_up_axis(m);
  const motion::Feet feet = motion::find_feet(m.skeleton, up);
  // 120 frames of the clip as a loop, their first and last poses far apart: the seam cuts. The
  // limit and the pops are measured against the loop's own frames.
  // Its root height is ramped so that the seam closes it, as a decoded loop's does.
  motion::Motion loop = cut(m, 200, 260, 60);
  const int n = loop.frames(), u = motion::guess_up_axis(m).axis;
  const double gap = loop.translations(0, u) - loop.translations(n - 1, u);
  for (int f = 0; f < n; ++f) loop.translations(f, u) += gap * f / (n - 1.0);
  const double limit = 1.2 * largest_step_of(loop);
  const Eigen::MatrixXd fk_in = motion::forward_kinematics(loop);
  const motion::SeamCarry carry_in = motion::seam_carry(loop, fk_in, up);
  auto seam_step = [&](const motion::Motion& x) {
    const Eigen::MatrixXd fk = motion::forward_kinematics(x);
    Eigen::MatrixXd two(2, fk.cols());
    two.row(0) = fk.row(fk.rows() - 1);
    for (int j = 0; j < x.joints(); ++j)
      two.block<1, 3>(1, 3 * j) = carry_in(fk.block<1, 3>(0, 3 * j).transpose()).transpose();
    return motion::mean_joint_step(two, 0, 1);
  };
  ASSERT_GT(seam_step(loop), 1.5 * limit);
  EXPECT_GE(motion::physical_quality(loop, loop, feet, up, true).pops, 1);

  const motion::PoseSpeedResult r = motion::limit_pose_speed(loop, limit, up, true);
  EXPECT_GE(r.limited_frames, 1);
  EXPECT_LE(seam_step(r.motion), limit * (1.0 + 1e-9));
  const Eigen::MatrixXd fk = motion::forward_kinematics(r.motion);
  for (int f = 1; f < r.motion.frames(); ++f)
    EXPECT_LE(motion::mean_joint_step(fk, f - 1, f), limit * (1.0 + 1e-9)) << f;
  EXPECT_EQ(motion::physical_quality(r.motion, loop, feet, up, true).pops, 0);
  EXPECT_TRUE(same_but_root_height(r.motion, loop, up.axis));
}

// A blend that crosses between parts of a climb taken at different heights lifts the root faster
// than the climber ever rose (the bundled 01_03 climb x a music clip: the root 1.7x the original's
// fastest step for ten frames): the height lags with the pose and catches up.
TEST(PoseSpeed, ARootThatRisesTooFastLagsAndCatchesUp) {
  const motion::Motion m = bundled();
  const motion::UpAxis up = motion::guess_up_axis(m);
  motion::Motion climb = cut(m, 100, 160, 60);  // frames 100..219, no cut in the pose
  const double rise = 0.3 * m.skeleton.rest_extent();
  for (int f = 60; f < climb.frames(); ++f) climb.translations(f, up.axis) += rise;
  const Eigen::MatrixXd fk_in = motion::forward_kinematics(climb);
  const double limit = 1.2 * motion::largest_mean_step(fk_in, {0, 60});
  ASSERT_GT(motion::mean_joint_step(fk_in, 59, 60), 2.0 * limit);
  const motion::PoseSpeedResult r = motion::limit_pose_speed(climb, limit, up, false);
  const Eigen::MatrixXd fk = motion::forward_kinematics(r.motion);
  for (int f = 1; f < r.motion.frames(); ++f)
    EXPECT_LE(motion::mean_joint_step(fk, f - 1, f), limit * (1.0 + 1e-9)) << f;
  EXPECT_GE(r.limited_frames, 2);
  // the height rises over those frames, never past the blend's, and is the blend's again after
  for (int f = 60; f < 60 + r.limited_frames; ++f) {
    EXPECT_LT(r.motion.translations(f, up.axis), climb.translations(f, up.axis)) << f;
    EXPECT_GT(r.motion.translations(f, up.axis),
              r.motion.translations(f - 1, up.axis) - 1e-9 * rise)
        << f;
  }
  EXPECT_TRUE(same_pose(r.motion, 119, climb, 119));
  EXPECT_TRUE(same_but_root_height(r.motion, climb, up.axis));
}
