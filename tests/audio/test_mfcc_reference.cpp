// The C++ MFCC against tools/mfcc_reference.py (an independent numpy implementation of librosa
// 0.10's documented algorithm) on identical input samples: every coefficient within 1e-3 after the
// dB step, the same frame count. Real clips from ../shared/data/audio (music and speech), plus a
// synthetic signal and non-default options.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "audio_test_util.hpp"
#include "mamm/control/audio.hpp"
#include "mamm/control/mfcc.hpp"
#include "test_data.hpp"

using namespace mamm;
using test::AudioTempDir;

namespace {

constexpr double kTolerance = 1e-3;  // absolute, on every coefficient (dB-scaled DCT units)

// Runs the reference on `samples` with `extra` options; the frames × n_mfcc result.
Eigen::MatrixXd reference_mfcc(const AudioTempDir& t, const std::vector<double>& samples,
                               const std::string& extra = "") {
  const std::string in = t.path("in.f64"), out = t.path("out.csv");
  test::write_f64(in, samples);
  int status = 0;
  test::run_capture(std::string(MAMM_REF_PYTHON) + " " + test::sh_quote(MAMM_MFCC_REFERENCE) + " " +
                        test::sh_quote(in) + " " + test::sh_quote(out) + " " + extra,
                    &status);
  EXPECT_EQ(status, 0) << "mfcc_reference.py failed";
  return test::read_csv(out);
}

double max_abs_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return INFINITY;
  return (a - b).cwiseAbs().maxCoeff();
}

bool have_reference() { return !std::string(MAMM_REF_PYTHON).empty(); }

}  // namespace

TEST(MfccReference, SyntheticChirpAndNoise) {
  if (!have_reference()) GTEST_SKIP() << "no python3 with numpy";
  AudioTempDir t;
  std::vector<double> y(3 * 22050 + 123);
  unsigned s = 12345;
  for (size_t i = 0; i < y.size(); ++i) {
    const double time = double(i) / 22050;
    s = s * 1664525u + 1013904223u;
    y[i] = 0.4 * std::sin(2 * std::numbers::pi * (100 + 1500 * time) * time) +
           0.05 * (double(s >> 8) / double(1 << 24) - 0.5);
  }
  const Eigen::MatrixXd cpp = control::mfcc(y);
  const Eigen::MatrixXd ref = reference_mfcc(t, y);
  ASSERT_EQ(cpp.rows(), ref.rows());
  ASSERT_EQ(cpp.cols(), ref.cols());
  EXPECT_LE(max_abs_diff(cpp, ref), kTolerance);
  // Non-default options take the same path in both.
  control::MfccOptions o;
  o.fps = 24;
  o.n_mfcc = 20;
  o.n_mels = 64;
  o.fmin = 50;
  o.fmax = 8000;
  o.top_db = 60;
  o.standardize = true;
  const Eigen::MatrixXd cpp2 = control::mfcc(y, o);
  const Eigen::MatrixXd ref2 = reference_mfcc(
      t, y, "--fps 24 --n-mfcc 20 --n-mels 64 --fmin 50 --fmax 8000 --top-db 60 --standardize");
  ASSERT_EQ(cpp2.rows(), 1 + static_cast<Eigen::Index>(y.size()) / 919);
  ASSERT_EQ(cpp2.rows(), ref2.rows());
  EXPECT_LE(max_abs_diff(cpp2, ref2), kTolerance);
}

#if MAMM_WITH_AUDIO

// Every shared clip (5 music: WAV, 2 FLAC, 2 OGG; 4 speech WAVs) decoded and resampled once by
// mamm, the same 22050 Hz samples fed to both implementations.
TEST(MfccReference, RealClipsMusicAndSpeech) {
  if (!have_reference()) GTEST_SKIP() << "no python3 with numpy";
  const auto dir = test::shared_data() / "audio";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no " << dir;
  std::vector<std::filesystem::path> clips;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) clips.push_back(e.path());
  }
  std::sort(clips.begin(), clips.end());
  AudioTempDir t;
  int music = 0, speech = 0, flac = 0, ogg = 0;
  for (const auto& f : clips) {
    const control::AudioClip clip = control::read_audio(f.string());
    const std::vector<double> mono = control::resample_audio(clip.samples, clip.sample_rate, 22050);
    const Eigen::MatrixXd cpp = control::mfcc(mono);
    const Eigen::MatrixXd ref = reference_mfcc(t, mono);
    ASSERT_EQ(cpp.rows(), static_cast<Eigen::Index>(1 + mono.size() / 735)) << f;
    ASSERT_EQ(cpp.rows(), ref.rows()) << f;
    ASSERT_EQ(ref.cols(), 40) << f;
    const double d = max_abs_diff(cpp, ref);
    EXPECT_LE(d, kTolerance) << f;
    std::printf(
        "[ mfcc     ] %-28s %5lld frames  max |C++ - numpy| = %.3g  (coefficients span "
        "%.0f..%.0f)\n",
        f.filename().string().c_str(), static_cast<long long>(cpp.rows()), d, cpp.minCoeff(),
        cpp.maxCoeff());
    const std::string kind = f.parent_path().filename().string();
    music += kind == "music", speech += kind == "speech";
    flac += f.extension() == ".flac", ogg += f.extension() == ".ogg";
  }
  EXPECT_GE(music, 2);
  EXPECT_GE(speech, 2);
  EXPECT_GE(flac, 1);
  EXPECT_GE(ogg, 1);
}

// The whole path against an independent one: sox decodes, mixes and resamples (`rate -v`, its own
// resampler, not libsoxr), numpy computes the MFCC. A 22050 Hz mono clip needs no
// resampling, so the two agree to the MFCC tolerance. Resampled clips differ where the two
// resamplers' anti-alias filters differ (the top mel bands, 9 kHz to Nyquist, whose dB values
// spread into every DCT coefficient); with fmax 9 kHz, inside both passbands, they agree closely.
TEST(MfccReference, FullPathAgainstSoxAndNumpy) {
  if (!have_reference() || std::string(MAMM_SOX).empty())
    GTEST_SKIP() << "no python3 with numpy, or no sox";
  const auto dir = test::shared_data() / "audio";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no " << dir;
  AudioTempDir t;
  struct Case {
    const char* file;
    double max_full, mean_full;  // all 128 bands: largest and mean absolute difference
    double max_9k, mean_9k;      // bands up to 9 kHz
  };
  for (const Case& c :
       {Case{"music/chromium-bsu_music_game.wav", kTolerance, kTolerance, kTolerance, kTolerance},
        Case{"music/loop_tabla.flac", 0.6, 0.15, 0.1, 0.01},
        Case{"music/lmms_909beat01.ogg", 0.6, 0.15, 0.1, 0.01},
        Case{"speech/a11wlk01.wav", 0.6, 0.15, 0.1, 0.01}}) {
    const std::string f = (dir / c.file).string();
    const std::string raw = t.path("sox.f32");
    int status = 0;
    test::run_capture(std::string(MAMM_SOX) + " -V1 " + test::sh_quote(f) +
                          " -t f32 -e floating-point -L -c 1 " + test::sh_quote(raw) +
                          " rate -v 22050",
                      &status);
    ASSERT_EQ(status, 0) << f;
    const std::string out = t.path("sox.csv");
    test::run_capture(std::string(MAMM_REF_PYTHON) + " " + test::sh_quote(MAMM_MFCC_REFERENCE) +
                          " " + test::sh_quote(raw) + " " + test::sh_quote(out),
                      &status);
    ASSERT_EQ(status, 0) << f;
    const Eigen::MatrixXd ref = test::read_csv(out);
    const control::Sequence s = control::load_audio(f, 30.0);
    ASSERT_EQ(s.frames(), ref.rows()) << f;
    const Eigen::ArrayXXd diff = (s.values - ref).cwiseAbs().array();
    // Below 9 kHz both resamplers are flat: any delay, gain or mixing error would show here.
    control::MfccOptions o;
    o.fmax = 9000;
    const std::string out9 = t.path("sox9.csv");
    test::run_capture(std::string(MAMM_REF_PYTHON) + " " + test::sh_quote(MAMM_MFCC_REFERENCE) +
                          " " + test::sh_quote(raw) + " " + test::sh_quote(out9) + " --fmax 9000",
                      &status);
    const Eigen::MatrixXd ref9 = test::read_csv(out9);
    const control::Sequence s9 = control::load_audio(f, o);
    ASSERT_EQ(s9.frames(), ref9.rows()) << f;
    const Eigen::ArrayXXd diff9 = (s9.values - ref9).cwiseAbs().array();
    std::printf(
        "[ fullpath ] %-28s max |mamm - sox+numpy| = %.3g, mean %.3g; below 9 kHz max %.3g, mean "
        "%.3g\n",
        c.file, diff.maxCoeff(), diff.mean(), diff9.maxCoeff(), diff9.mean());
    EXPECT_LE(diff.maxCoeff(), c.max_full) << f;
    EXPECT_LE(diff.mean(), c.mean_full) << f;
    EXPECT_LE(diff9.maxCoeff(), c.max_9k) << f;
    EXPECT_LE(diff9.mean(), c.mean_9k) << f;
  }
}

#endif
