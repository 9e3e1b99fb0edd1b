// Generated controls: the Fig. 6 waveforms and label strips, and their round trips.
#include <gtest/gtest.h>

#include "control_test_util.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/control/generate.hpp"
#include "mamm/control/load.hpp"

using namespace mamm;

TEST(ControlGenerate, FrequencyChangesWithContinuousPhase) {
  control::WaveSpec spec;
  spec.frequencies = {0.5, 1.5};  // periods of 60 and 20 frames at 30 fps
  spec.seconds = 16;
  const control::Sequence w = control::make_wave(spec);
  ASSERT_EQ(w.frames(), 481);
  // Phase in cycles: 0.5 t for t < 8 s, then 4 + 1.5 (t - 8): continuous at the change.
  for (int i = 0; i < w.frames(); ++i) {
    const double t = i / 30.0;
    const double cycles = t < 8.0 ? 0.5 * t : 4.0 + 1.5 * (t - 8.0);
    EXPECT_NEAR(w.values(i, 0), std::sin(2 * M_PI * cycles), 1e-9) << i;
  }
  EXPECT_NEAR(align::dominant_period(w.values.topRows(240)), 60.0, 1.2);
  EXPECT_NEAR(align::dominant_period(w.values.bottomRows(240)), 20.0, 0.4);
  // No jump at the change of frequency (t = 8 s): neighbouring samples stay close.
  const Eigen::VectorXd d = (w.values.bottomRows(480) - w.values.topRows(480)).cwiseAbs();
  EXPECT_LT(d.maxCoeff(), 2 * M_PI * 1.5 / 30 + 1e-9);
}

TEST(ControlGenerate, CentreAlternatesAndShapes) {
  control::WaveSpec spec;
  spec.frequencies = {1.0};
  spec.seconds = 8;
  spec.center_alternate = 2.0;
  spec.center_period = 2.0;
  const control::Sequence w = control::make_wave(spec);
  EXPECT_NEAR(w.values.topRows(60).mean(), 2.0, 0.05);
  EXPECT_NEAR(w.values.middleRows(60, 60).mean(), -2.0, 0.05);
  spec.center_alternate = 0;
  spec.shape = control::WaveShape::Square;
  const control::Sequence sq = control::make_wave(spec);
  EXPECT_TRUE(((sq.values.array() == 1.0) || (sq.values.array() == -1.0)).all());
  spec.shape = control::WaveShape::Triangle;
  spec.frequencies = {0.5};  // a quarter cycle is 15 frames: peaks and troughs are sampled
  const control::Sequence tri = control::make_wave(spec);
  EXPECT_NEAR(tri.values(15, 0), 1.0, 1e-12);
  EXPECT_NEAR(tri.values(45, 0), -1.0, 1e-12);
  EXPECT_NEAR(tri.values(30, 0), 0.0, 1e-12);
  EXPECT_NEAR(tri.values(5, 0), 1.0 / 3.0, 1e-12);
  spec.frequencies = {};
  EXPECT_THROW(control::make_wave(spec), std::invalid_argument);
  EXPECT_THROW(control::parse_wave_shape("saw"), std::invalid_argument);
}

TEST(ControlGenerate, WaveJsonAndLabelsTextRoundTripExactly) {
  const test::TempDir dir;
  control::WaveSpec spec;
  spec.frequencies = {0.7, 2.3};
  const control::Sequence w = control::make_wave(spec);
  const control::Sequence back =
      control::load_wave(dir.write("w.json", control::wave_json(w)), 99.0);
  EXPECT_EQ(back.fps, w.fps);
  EXPECT_EQ(back.values, w.values);  // shortest round-trip numbers: exact
  const control::Sequence l = control::parse_labels("walk:2s jump:15 walk:20", "pattern", 30.0);
  EXPECT_EQ(control::labels_text(l), "walk:60 jump:15 walk:20\n");
  const control::Sequence l2 = control::parse_labels(control::labels_text(l), "again", 30.0);
  EXPECT_EQ(l2.values, l.values);
  EXPECT_EQ(l2.labels, l.labels);
}
