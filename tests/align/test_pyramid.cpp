#include <gtest/gtest.h>

#include "mamm/align/align.hpp"

using namespace mamm;

TEST(Pyramid, GenMMRuleGivesSixStages) {
  EXPECT_EQ(align::pyramid(594, 6, 11), (std::vector<int>{148, 197, 263, 351, 468, 594}));
  EXPECT_EQ(align::pyramid(1441, 6, 11), (std::vector<int>{360, 480, 640, 853, 1137, 1441}));
  EXPECT_EQ(align::pyramid(60, 6, 11), (std::vector<int>{15, 20, 27, 36, 48, 60}));
  for (int n = 60; n <= 1441; n += 7) EXPECT_EQ(align::pyramid(n, 6, 11).size(), 6u) << n;
}

TEST(Pyramid, FewerStagesKeepTheFinestAndShortClipsStayAboveOnePatch) {
  EXPECT_EQ(align::pyramid(594, 1, 11), (std::vector<int>{594}));
  EXPECT_EQ(align::pyramid(594, 3, 11), (std::vector<int>{351, 468, 594}));
  for (int l : align::pyramid(20, 6, 11)) EXPECT_GE(l, 11);
}

TEST(Resample, AlignCornersFalseAndCircular) {
  const Eigen::MatrixXd x = (Eigen::MatrixXd(4, 1) << 0, 1, 2, 3).finished();
  const Eigen::MatrixXd up = align::resample_frames(x, 8, false);
  // pos(j) = (j + 0.5) / 2 - 0.5: 0 (clamped), 0.25, 0.75, 1.25, ... 3 (clamped).
  EXPECT_DOUBLE_EQ(up(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(up(1, 0), 0.25);
  EXPECT_DOUBLE_EQ(up(7, 0), 3.0);
  const Eigen::MatrixXd c = align::resample_frames(x, 8, true);
  // pos(0) = -0.25 wraps to 3.75: a quarter of the last frame, three quarters of the first.
  EXPECT_DOUBLE_EQ(c(0, 0), 0.25 * 3 + 0.75 * 0);
}
