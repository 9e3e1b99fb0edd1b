#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <vector>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {

struct Clip {
  motion::Motion motion;
  motion::UpAxis up;
  motion::Feet feet;
  double extent = 1.0;
};

Clip load(const std::filesystem::path& path) {
  Clip c;
  c.motion = io::read_bvh(path.string());
  c.up = motion::guess_up_axis(c.motion);
  c.feet = motion::find_feet(c.motion.skeleton, c.up);
  c.extent = c.motion.skeleton.rest_extent();
  return c;
}

Clip bundled() { return load(test::repo_data() / "cmu_01_01_30fps.bvh"); }

// The first frames of a motion.
motion::Motion head(const motion::Motion& m, int frames) {
  motion::Motion out = m;
  out.translations = m.translations.topRows(frames);
  out.rotations.resize(static_cast<size_t>(frames) * static_cast<size_t>(m.joints()));
  return out;
}

// Turns one frame's whole body by `degrees` about the up axis (through its root).
void turn_frame(motion::Motion& m, int f, const motion::UpAxis& up, double degrees) {
  m.rotation(f, 0) =
      Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, up.vector()) * m.rotation(f, 0);
}

// Frame 0's pose held for `frames` frames while the root glides by `step` per frame.
motion::Motion glide(const motion::Motion& m, int frames, const Eigen::Vector3d& step) {
  motion::Motion out = head(m, 1);
  out.resize(frames);
  for (int f = 0; f < frames; ++f) {
    out.translations.row(f) = m.translations.row(0);
    out.translations.block<1, 3>(f, 0) += (f * step).transpose();
    for (int j = 0; j < m.joints(); ++j) out.rotation(f, j) = m.rotation(0, j);
  }
  return out;
}

}  // namespace

TEST(PhysicalQuality, AClipAgainstItselfIsClean) {
  std::vector<std::filesystem::path> files = {test::repo_data() / "cmu_01_01_30fps.bvh",
                                              test::repo_data() / "cmu_01_03_30fps_12s.bvh"};
  for (const char* f :
       {"cmu_mb/01_01.bvh", "derived_30fps/131_01_30fps.bvh", "derived_30fps/002_01_30fps.bvh",
        "cmu_cc_library/005_01.bvh", "cmu_sl/60_10_scaled.bvh"}) {
    const auto path = test::shared_data() / "motion" / f;
    if (std::filesystem::exists(path)) files.push_back(path);
  }
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const Clip c = load(path);
    const motion::PhysicalQuality q = motion::physical_quality(c.motion, c.motion, c.feet, c.up);
    EXPECT_EQ(q.pops, 0);
    EXPECT_EQ(q.flips, 0);
    EXPECT_EQ(q.largest_turn_degrees, q.original_largest_turn_degrees);
    EXPECT_EQ(q.root_height_outside, 0.0);
    EXPECT_EQ(q.lowest_height_outside, 0.0);
    EXPECT_GT(q.foot_skate, 0.0);
    EXPECT_EQ(q.foot_skate, q.original_foot_skate);
    EXPECT_EQ(q.foot_skate_ratio, 1.0);
    EXPECT_GT(q.contact_share, 0.0);
    EXPECT_LT(q.contact_share, 1.0);
    EXPECT_EQ(q.contact_share, q.original_contact_share);
  }
}

TEST(PhysicalQuality, FeetHoveringAboveTheFloorLowerTheContactShareNotTheSkate) {
  // The body raised by 0.1 skeleton heights from frame h on (above the 0.03 contact band): every
  // contact pair from h - 1 on is gone, so the share is the first h frames' contact pairs over all
  // pairs, and the foot skate is theirs alone: it cannot see the hovering.
  const Clip c = bundled();
  const int nf = c.motion.frames();
  const int h = nf / 2;
  motion::Motion out = c.motion;
  for (int f = h; f < nf; ++f)
    out.translations.block<1, 3>(f, 0) += (0.1 * c.extent * c.up.vector()).transpose();
  const motion::PhysicalQuality q = motion::physical_quality(out, c.motion, c.feet, c.up);
  const motion::PhysicalQuality first =
      motion::physical_quality(head(c.motion, h), c.motion, c.feet, c.up);
  const motion::PhysicalQuality self = motion::physical_quality(c.motion, c.motion, c.feet, c.up);
  EXPECT_NEAR(q.contact_share, first.contact_share * (h - 1) / (nf - 1), 1e-12);
  EXPECT_GT(q.contact_share, 0.0);
  EXPECT_LT(q.contact_share, 0.75 * self.contact_share);
  EXPECT_EQ(q.original_contact_share, self.contact_share);
  EXPECT_NEAR(q.foot_skate, first.foot_skate, 1e-12);
}

TEST(PhysicalQuality, AFrameTurnedAroundIsAFlip) {
  const Clip c = bundled();
  motion::Motion out = c.motion;
  turn_frame(out, 200, c.up, 180.0);
  const motion::PhysicalQuality q = motion::physical_quality(out, c.motion, c.feet, c.up);
  // Into the turned frame and out of it.
  EXPECT_EQ(q.flips, 2);
  EXPECT_GT(q.largest_turn_degrees, 150.0);
  EXPECT_LT(q.original_largest_turn_degrees, 45.0);
  // Without feet the heading is the root's own left-right axis: the same flips.
  const motion::PhysicalQuality nf = motion::physical_quality(out, c.motion, motion::Feet{}, c.up);
  EXPECT_EQ(nf.flips, 2);
  EXPECT_EQ(nf.foot_skate, 0.0);
  EXPECT_EQ(nf.foot_skate_ratio, 1.0);
  // A turn of 30 degrees in one frame is below the 45-degree floor.
  motion::Motion small = c.motion;
  turn_frame(small, 200, c.up, 30.0);
  EXPECT_EQ(motion::physical_quality(small, c.motion, c.feet, c.up).flips, 0);
}

TEST(PhysicalQuality, ALiftedClipLeavesTheHeightRange) {
  const Clip c = bundled();
  ASSERT_EQ(c.up.axis, 1);
  ASSERT_TRUE(c.up.positive);
  const int n = c.motion.frames();
  // The original's root heights straight from the file (the root's translation is its position),
  // and the lowest point of each frame over joints and end sites.
  std::vector<double> root(static_cast<size_t>(n)), lowest(static_cast<size_t>(n));
  const Eigen::MatrixXd fk = motion::forward_kinematics(c.motion);
  const Eigen::MatrixXd ends = motion::end_site_positions(c.motion);
  for (int f = 0; f < n; ++f) {
    root[static_cast<size_t>(f)] = c.motion.translation(f, 0).y();
    double lo = fk(f, 1);
    for (int j = 0; j < fk.cols() / 3; ++j) lo = std::min(lo, fk(f, 3 * j + 1));
    for (int e = 0; e < ends.cols() / 3; ++e) lo = std::min(lo, ends(f, 3 * e + 1));
    lowest[static_cast<size_t>(f)] = lo;
  }
  const double root_hi = *std::max_element(root.begin(), root.end());
  const double low_hi = *std::max_element(lowest.begin(), lowest.end());
  // A ramp from 0 to 0.3 skeleton heights: the worst frame sets the figure.
  auto lift = [&](int f) { return 0.3 * c.extent * f / (n - 1); };
  motion::Motion out = c.motion;
  double expect_root = 0.0, expect_low = 0.0;
  for (int f = 0; f < n; ++f) {
    out.translations(f, 1) += lift(f);
    expect_root = std::max(expect_root, root[static_cast<size_t>(f)] + lift(f) - root_hi);
    expect_low = std::max(expect_low, lowest[static_cast<size_t>(f)] + lift(f) - low_hi);
  }
  expect_root /= c.extent;
  expect_low /= c.extent;
  const motion::PhysicalQuality q = motion::physical_quality(out, c.motion, c.feet, c.up);
  EXPECT_NEAR(q.root_height_outside, expect_root, 1e-9);
  EXPECT_NEAR(q.lowest_height_outside, expect_low, 1e-9);
  // The root's range on this clip spans about 0.2 skeleton heights (jumps), so the ramp leaves
  // it by less than its 0.3.
  EXPECT_GT(q.root_height_outside, 0.05);
  EXPECT_LT(q.root_height_outside, 0.3);
  EXPECT_EQ(q.pops, 0);
  EXPECT_EQ(q.flips, 0);

  // Lifted by a constant 0.3: the frame at the original's top is 0.3 above it.
  motion::Motion up = c.motion;
  up.translations.col(1).array() += 0.3 * c.extent;
  const motion::PhysicalQuality u = motion::physical_quality(up, c.motion, c.feet, c.up);
  EXPECT_NEAR(u.root_height_outside, 0.3, 1e-9);
  EXPECT_NEAR(u.lowest_height_outside, 0.3, 1e-9);
  // Sunk by 0.1: below the range.
  motion::Motion down = c.motion;
  down.translations.col(1).array() -= 0.1 * c.extent;
  EXPECT_NEAR(motion::physical_quality(down, c.motion, c.feet, c.up).root_height_outside, 0.1,
              1e-9);
}

TEST(PhysicalQuality, FeetSlidingOnTheFloorRaiseTheSkateRatio) {
  const Clip c = bundled();
  const double slide = 0.5;  // skeleton heights per second along X
  motion::Motion out = c.motion;
  for (int f = 0; f < out.frames(); ++f) out.translations(f, 0) += slide * c.extent * f / out.fps;
  const motion::PhysicalQuality q = motion::physical_quality(out, c.motion, c.feet, c.up);
  const motion::PhysicalQuality self = motion::physical_quality(c.motion, c.motion, c.feet, c.up);
  // Same contact pairs (heights unchanged), each foot's speed changed by exactly `slide`.
  EXPECT_NEAR(q.original_foot_skate, self.foot_skate, 1e-12);
  EXPECT_GE(q.foot_skate, slide - self.foot_skate - 1e-9);
  EXPECT_LE(q.foot_skate, slide + self.foot_skate + 1e-9);
  EXPECT_GT(q.foot_skate_ratio, 3.0);
  EXPECT_EQ(q.root_height_outside, 0.0);
  EXPECT_EQ(q.flips, 0);
}

TEST(PhysicalQuality, TheLoopSeamCounts) {
  const Clip c = bundled();
  // A pose gliding forward: the seam carries the first frame on from the last, so a loop of it is
  // seamless.
  const Eigen::Vector3d step(0.01 * c.extent, 0.0, 0.005 * c.extent);
  const motion::Motion g = glide(c.motion, 60, step);
  const motion::PhysicalQuality smooth = motion::physical_quality(g, g, c.feet, c.up, true);
  EXPECT_EQ(smooth.pops, 0);
  EXPECT_EQ(smooth.flips, 0);

  // The clip's first frames up to the highest point of a jump: the loop jumps back to standing.
  int top = 0;
  for (int f = 0; f < 150; ++f) {
    if (c.motion.translation(f, 0).y() > c.motion.translation(top, 0).y()) top = f;
  }
  const motion::Motion cut = head(c.motion, top + 1);
  EXPECT_EQ(motion::physical_quality(cut, c.motion, c.feet, c.up, false).pops, 0);
  EXPECT_EQ(motion::physical_quality(cut, c.motion, c.feet, c.up, true).pops, 1);

  // The last frame turned around: one flip into it, and with a loop one more out of it.
  motion::Motion turned = g;
  turn_frame(turned, turned.frames() - 1, c.up, 180.0);
  EXPECT_EQ(motion::physical_quality(turned, g, c.feet, c.up, false).flips, 1);
  EXPECT_EQ(motion::physical_quality(turned, g, c.feet, c.up, true).flips, 2);
}

TEST(PhysicalQuality, RejectsADifferentSkeleton) {
  const Clip c = bundled();
  motion::Motion other = c.motion;
  other.skeleton.joints.pop_back();
  EXPECT_THROW((void)motion::physical_quality(other, c.motion, c.feet, c.up),
               std::invalid_argument);
}
