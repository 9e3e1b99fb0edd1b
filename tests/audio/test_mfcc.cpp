// MFCC (librosa 0.10 defaults) without files: options, mel scale, filterbank, frame counts,
// silence, a pure tone's mel band, and standardisation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/control/mfcc.hpp"

using namespace mamm;
using control::MfccOptions;

namespace {

std::vector<double> tone(double hz, double seconds, double rate = 22050, double amp = 0.5) {
  std::vector<double> y(static_cast<size_t>(seconds * rate));
  for (size_t i = 0; i < y.size(); ++i)
    y[i] = amp * std::sin(2 * std::numbers::pi * hz * static_cast<double>(i) / rate);
  return y;
}

}  // namespace

TEST(MfccOptions, DefaultsAreLibrosasWithA30FpsHop) {
  const MfccOptions o;
  EXPECT_EQ(o.n_mfcc, 40);
  EXPECT_EQ(o.n_fft, 2048);
  EXPECT_EQ(o.n_mels, 128);
  EXPECT_EQ(o.sample_rate, 22050);
  EXPECT_EQ(o.fps, 30);
  EXPECT_EQ(o.fmin, 0);
  EXPECT_EQ(o.upper_hz(), 11025);
  EXPECT_EQ(o.top_db, 80);
  EXPECT_FALSE(o.standardize);
  EXPECT_EQ(o.threads, 0);
  EXPECT_EQ(o.hop(), 735);
  EXPECT_EQ(o.validate(), "");
  MfccOptions p;
  p.fps = 24;  // 918.75 samples
  EXPECT_EQ(p.hop(), 919);
  p.fps = 60;  // 367.5: half away from zero
  EXPECT_EQ(p.hop(), 368);
}

TEST(MfccOptions, ValidateNamesTheProblem) {
  auto msg = [](auto edit) {
    MfccOptions o;
    edit(o);
    return o.validate();
  };
  EXPECT_EQ(msg([](MfccOptions& o) { o.fps = 0; }), "fps must be a positive number");
  EXPECT_EQ(msg([](MfccOptions& o) { o.fps = 1e9; }),
            "the hop round(sample_rate / fps) must be at least one sample");
  EXPECT_EQ(msg([](MfccOptions& o) { o.sample_rate = -1; }),
            "sample_rate must be a positive number of Hz");
  EXPECT_EQ(msg([](MfccOptions& o) { o.n_fft = 2047; }), "n_fft must be even, from 16 to 65536");
  EXPECT_EQ(msg([](MfccOptions& o) { o.n_mels = 0; }), "n_mels must be from 1 to n_fft / 2 + 1");
  EXPECT_EQ(msg([](MfccOptions& o) { o.n_mfcc = 129; }), "n_mfcc must be from 1 to n_mels");
  EXPECT_EQ(msg([](MfccOptions& o) { o.fmin = -5; }), "fmin must be 0 Hz or more");
  EXPECT_EQ(msg([](MfccOptions& o) { o.fmax = 20000; }),
            "fmax must not exceed the Nyquist frequency sample_rate / 2");
  EXPECT_EQ(msg([](MfccOptions& o) { o.fmin = 6000, o.fmax = 5000; }), "fmin must be below fmax");
  EXPECT_EQ(msg([](MfccOptions& o) { o.top_db = NAN; }),
            "top_db must be a number (0 or less keeps the full range)");
  EXPECT_EQ(msg([](MfccOptions& o) { o.threads = -1; }),
            "threads must be from 0 (one per core) to 64");
  EXPECT_EQ(msg([](MfccOptions& o) { o.threads = 65; }),
            "threads must be from 0 (one per core) to 64");
  MfccOptions bad;
  bad.n_mfcc = 0;
  try {
    control::mfcc(std::vector<double>(100), bad);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "MFCC options: n_mfcc must be from 1 to n_mels");
  }
}

TEST(MelScale, SlaneyValues) {
  EXPECT_DOUBLE_EQ(control::hz_to_mel(0), 0);
  EXPECT_DOUBLE_EQ(control::hz_to_mel(60), 0.9);  // librosa's documented example
  EXPECT_DOUBLE_EQ(control::hz_to_mel(440), 6.6);
  EXPECT_DOUBLE_EQ(control::hz_to_mel(1000), 15);
  EXPECT_NEAR(control::hz_to_mel(6400), 42, 1e-12);  // 27 log steps of ln(6.4)/27 above 1000 Hz
  for (double hz : {0.0, 30.0, 999.9, 1000.0, 1234.5, 11025.0}) {
    EXPECT_NEAR(control::mel_to_hz(control::hz_to_mel(hz)), hz, 1e-9 * (1 + hz));
  }
}

TEST(MelFilterbank, ShapeNormalisationAndLibrosasDocumentedValue) {
  const Eigen::MatrixXd w = control::mel_filterbank(MfccOptions{});
  ASSERT_EQ(w.rows(), 128);
  ASSERT_EQ(w.cols(), 1025);
  EXPECT_GE(w.minCoeff(), 0.0);
  for (int i = 0; i < 128; ++i) EXPECT_GT(w.row(i).maxCoeff(), 0.0) << "empty band " << i;
  // librosa.filters.mel(sr=22050, n_fft=2048) docs: [0, 1] ≈ 0.016. By hand: band 0 spans
  // 0..51.59 Hz with its peak at 25.79 Hz; bin 1 is 10.77 Hz; 10.77 / 25.79 · 2 / 51.59.
  const double f1 = control::mel_to_hz(control::hz_to_mel(11025) / 129),
               f2 = control::mel_to_hz(2 * control::hz_to_mel(11025) / 129);
  EXPECT_NEAR(w(0, 1), (22050.0 / 2048) / f1 * 2 / f2, 1e-12);
  EXPECT_NEAR(w(0, 1), 0.016, 5e-4);
  EXPECT_EQ(w(0, 0), 0.0);
}

TEST(Mfcc, SameBitsForAnyThreadCount) {
  // 10 s of a chord and a sweep: 301 frames, five chunks of 64 and a partial one.
  std::vector<double> y = tone(440, 10.0);
  for (size_t i = 0; i < y.size(); ++i)
    y[i] += 0.2 * std::sin(1e-5 * static_cast<double>(i) * static_cast<double>(i));
  MfccOptions o;
  o.threads = 1;
  const Eigen::MatrixXd one = control::mfcc(y, o);
  ASSERT_EQ(one.rows(), 301);
  for (const int threads : {2, 3, 0}) {
    o.threads = threads;
    EXPECT_TRUE(control::mfcc(y, o) == one) << threads << " threads";
  }
}

TEST(Mfcc, FrameCountIsOnePlusLengthOverHop) {
  for (size_t n : {0u, 1u, 734u, 735u, 736u, 2048u, 22050u}) {
    const Eigen::MatrixXd m = control::mfcc(std::vector<double>(n, 0.0));
    EXPECT_EQ(m.rows(), static_cast<Eigen::Index>(1 + n / 735)) << n << " samples";
    EXPECT_EQ(m.cols(), 40);
  }
}

TEST(Mfcc, SilenceIsTheDbFloorInC0Only) {
  // Every mel cell is at amin = 1e-10, i.e. -100 dB: c0 = -100·sqrt(128), the rest 0.
  const Eigen::MatrixXd m = control::mfcc(std::vector<double>(22050, 0.0));
  for (Eigen::Index t = 0; t < m.rows(); ++t) {
    EXPECT_NEAR(m(t, 0), -100 * std::sqrt(128.0), 1e-9);
    EXPECT_LT(m.row(t).tail(39).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Mfcc, NonFiniteSampleIsRefused) {
  std::vector<double> y(1000, 0.0);
  y[17] = NAN;
  try {
    control::mfcc(y);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "MFCC input: sample 17 is not finite");
  }
}

TEST(Mfcc, PureToneLandsInTheMelBandTheFormulaPredicts) {
  const MfccOptions o;
  const double step =
      control::hz_to_mel(o.upper_hz()) / (o.n_mels + 1);  // band centres at (b+1)·step mel
  for (double hz : {440.0, 1000.0, 3000.0}) {
    const int expected = static_cast<int>(std::lround(control::hz_to_mel(hz) / step)) - 1;
    const Eigen::MatrixXd mel = control::mel_power(tone(hz, 2.0), o);
    // Interior frames only (the first and last are half zero padding).
    const Eigen::VectorXd mean = mel.middleRows(2, mel.rows() - 4).colwise().mean().transpose();
    Eigen::Index best = 0;
    mean.maxCoeff(&best);
    EXPECT_EQ(best, expected) << hz << " Hz";
    // Bands three or more away get less than 1/1000 of the peak (Hann leakage is that narrow).
    for (Eigen::Index b = 0; b < mean.size(); ++b) {
      if (std::abs(b - expected) >= 3) {
        EXPECT_LT(mean[b], 1e-3 * mean[expected]) << hz << " Hz, band " << b;
      }
    }
  }
  // 1000 Hz is 15 mel; the band centres are 0.3869 mel apart, so band 38 (centre 15.09 mel).
  EXPECT_EQ(std::lround(control::hz_to_mel(1000) / step) - 1, 38);
}

TEST(Mfcc, StandardizeGivesZeroMeanUnitVariance) {
  std::vector<double> y = tone(440, 1.0);
  const std::vector<double> b = tone(3000, 1.0, 22050, 0.2);
  y.insert(y.end(), b.begin(), b.end());
  MfccOptions o;
  o.standardize = true;
  const Eigen::MatrixXd m = control::mfcc(y, o);
  const Eigen::MatrixXd raw = control::mfcc(y);
  ASSERT_EQ(m.rows(), raw.rows());
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    EXPECT_NEAR(m.col(c).mean(), 0.0, 1e-12);
    EXPECT_NEAR(m.col(c).squaredNorm() / static_cast<double>(m.rows()), 1.0, 1e-9);
    // The same column up to an affine map with positive slope.
    const double slope = (m(10, c) - m(50, c)) / (raw(10, c) - raw(50, c));
    EXPECT_GT(slope, 0.0);
  }
  Eigen::MatrixXd constant = Eigen::MatrixXd::Constant(5, 2, 0.1);
  constant(2, 1) = 1.0;
  control::standardize_columns(constant);
  EXPECT_EQ(constant.col(0).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(constant.col(1).mean(), 0.0, 1e-15);
}
