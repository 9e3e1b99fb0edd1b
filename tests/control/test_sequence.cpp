// Resampling a control to the working rate and stretching it to a length.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/control/sequence.hpp"

using namespace mamm;

namespace {

// #frames by 1 ramp 0, 1, 2, ... at `fps`.
control::Sequence ramp(int frames, double fps) {
  control::Sequence s;
  s.kind = "wave";
  s.fps = fps;
  s.values.resize(frames, 1);
  for (int i = 0; i < frames; ++i) s.values(i, 0) = i;
  return s;
}

// One-hot labels: `ids[f]` is the label of frame f, `n` labels.
control::Sequence one_hot(const std::vector<int>& ids, int n, double fps) {
  control::Sequence s;
  s.kind = "labels";
  s.fps = fps;
  for (int i = 0; i < n; ++i) s.labels.push_back(std::to_string(i));
  s.values = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(ids.size()), n);
  for (size_t f = 0; f < ids.size(); ++f) s.values(static_cast<Eigen::Index>(f), ids[f]) = 1.0;
  return s;
}

void expect_one_hot(const control::Sequence& s) {
  for (int f = 0; f < s.frames(); ++f) {
    EXPECT_EQ(s.values.row(f).sum(), 1.0) << f;
    EXPECT_EQ(s.values.row(f).maxCoeff(), 1.0) << f;
    EXPECT_EQ(s.values.row(f).minCoeff(), 0.0) << f;
  }
}

}  // namespace

TEST(ControlResample, DoublingTheRateDoublesFramesMinusOne) {
  const control::Sequence s = ramp(31, 30.0);
  const control::Sequence r = control::resample(s, 60.0);
  EXPECT_EQ(r.fps, 60.0);
  EXPECT_EQ(r.kind, "wave");
  ASSERT_EQ(r.frames(), 2 * (31 - 1) + 1);
  EXPECT_DOUBLE_EQ(r.duration(), s.duration());
  for (int j = 0; j < r.frames(); ++j) EXPECT_NEAR(r.values(j, 0), j / 2.0, 1e-12) << j;
}

TEST(ControlResample, HalvingTheRateKeepsEveryOtherFrame) {
  const control::Sequence r = control::resample(ramp(31, 30.0), 15.0);
  ASSERT_EQ(r.frames(), 16);
  for (int j = 0; j < r.frames(); ++j) EXPECT_NEAR(r.values(j, 0), 2.0 * j, 1e-12) << j;
  // An even count: 30 frames span 29/30 s, floor(29/30 * 15) + 1 = 15 frames.
  EXPECT_EQ(control::resample(ramp(30, 30.0), 15.0).frames(), 15);
}

TEST(ControlResample, NonIntegerRatio) {
  // 1 s at 30 fps -> 25 frames at 24 fps; 1 s at 24 fps -> 31 frames at 30 fps (slack for
  // rounding).
  const control::Sequence a = control::resample(ramp(31, 30.0), 24.0);
  ASSERT_EQ(a.frames(), 25);
  EXPECT_NEAR(a.values(24, 0), 30.0, 1e-9);
  EXPECT_NEAR(a.values(1, 0), 1.25, 1e-12);
  const control::Sequence b = control::resample(ramp(25, 24.0), 30.0);
  ASSERT_EQ(b.frames(), 31);
  EXPECT_NEAR(b.values(30, 0), 24.0, 1e-9);
}

TEST(ControlResample, SameRateIsACopy) {
  const control::Sequence s = ramp(7, 30.0);
  const control::Sequence r = control::resample(s, 30.0);
  EXPECT_EQ(r.values, s.values);
  EXPECT_EQ(r.fps, 30.0);
}

TEST(ControlResample, LabelsStayOneHot) {
  // a a a b b b a at 30 fps -> 13 frames at 60 fps, nearest sample.
  const control::Sequence s = one_hot({0, 0, 0, 1, 1, 1, 0}, 2, 30.0);
  const control::Sequence r = control::resample(s, 60.0);
  ASSERT_EQ(r.frames(), 13);
  EXPECT_EQ(r.labels, s.labels);
  EXPECT_EQ(r.kind, "labels");
  expect_one_hot(r);
  for (int j = 0; j < r.frames(); ++j) {
    const int src = static_cast<int>(std::lround(j / 2.0));
    EXPECT_EQ(r.values.row(j), s.values.row(src)) << j;
  }
  const control::Sequence d = control::resample(s, 7.0);
  expect_one_hot(d);
}

TEST(ControlResample, BadRate) {
  EXPECT_THROW(control::resample(ramp(3, 30.0), 0.0), std::invalid_argument);
  EXPECT_THROW(control::resample(ramp(3, 30.0), -1.0), std::invalid_argument);
  EXPECT_THROW(control::resample(ramp(3, 30.0), std::numeric_limits<double>::infinity()),
               std::invalid_argument);
}

TEST(ControlStretch, ToAnExactLengthKeepingTheRate) {
  const control::Sequence s = ramp(11, 30.0);
  const control::Sequence r = control::stretch(s, 21);
  EXPECT_EQ(r.fps, 30.0);
  ASSERT_EQ(r.frames(), 21);
  for (int j = 0; j < 21; ++j) EXPECT_NEAR(r.values(j, 0), j / 2.0, 1e-12) << j;
  const control::Sequence c = control::stretch(s, 6);
  ASSERT_EQ(c.frames(), 6);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(c.values(j, 0), 2.0 * j, 1e-12) << j;
  const control::Sequence one = control::stretch(s, 1);
  ASSERT_EQ(one.frames(), 1);
  EXPECT_EQ(one.values(0, 0), 0.0);
  EXPECT_EQ(control::stretch(s, 11).values, s.values);
}

TEST(ControlStretch, LabelsStayOneHot) {
  const control::Sequence s = one_hot({0, 0, 1, 1, 2, 2}, 3, 30.0);
  const control::Sequence r = control::stretch(s, 17);
  ASSERT_EQ(r.frames(), 17);
  expect_one_hot(r);
  EXPECT_EQ(r.values(0, 0), 1.0);
  EXPECT_EQ(r.values(16, 2), 1.0);
}

TEST(ControlStretch, BadLength) {
  EXPECT_THROW(control::stretch(ramp(3, 30.0), 0), std::invalid_argument);
  EXPECT_THROW(control::stretch(ramp(3, 30.0), -4), std::invalid_argument);
}
