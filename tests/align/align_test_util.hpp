// Real CMU clips as feature matrices for the alignment tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"
#include "test_data.hpp"

namespace mamm::test {

/// A shared clip at 30 fps, leading outlier frames dropped, optionally cut to `max_frames`.
inline motion::Motion clip(const std::string& rel, int max_frames = 0) {
  motion::Motion m =
      motion::resample(io::read_bvh((shared_data() / "motion" / rel).string()), 30.0);
  m = motion::drop_leading(m, motion::leading_outliers(m));
  if (max_frames > 0 && m.frames() > max_frames) {
    m.translations.conservativeResize(max_frames, Eigen::NoChange);
    m.rotations.resize(static_cast<size_t>(max_frames) * m.joints());
  }
  return m;
}

inline Eigen::MatrixXd features(const motion::Motion& m) {
  return motion::encode(m, motion::feature_layout(m));
}

inline Eigen::MatrixXd sine(int frames, double period) {
  Eigen::MatrixXd y(frames, 1);
  for (int t = 0; t < frames; ++t) y(t, 0) = std::sin(2.0 * M_PI * t / period);
  return y;
}

#define MAMM_REQUIRE_SHARED()                                           \
  if (!std::filesystem::exists(::mamm::test::shared_data() / "motion")) \
  GTEST_SKIP() << "../shared/data absent"

}  // namespace mamm::test
