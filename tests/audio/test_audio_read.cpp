// Audio decoding (libsndfile) against sox, the mono mix, resampling (libsoxr), and the
// exact error texts for broken, empty, zero-length, truncated, too long and lying files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "audio_test_util.hpp"
#include "mamm/control/audio.hpp"
#include "test_data.hpp"

using namespace mamm;
using test::audio_error_of;
using test::AudioTempDir;
using test::wav_bytes;

#if MAMM_WITH_AUDIO

namespace {

std::vector<std::filesystem::path> shared_clips() {
  std::vector<std::filesystem::path> out;
  const auto dir = test::shared_data() / "audio";
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string x = e.path().extension().string();
    if (e.is_regular_file() && (x == ".wav" || x == ".flac" || x == ".ogg"))
      out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// `sox FILE -t f32 -c 1 -`: sox's own decode, channels averaged (sox's -c 1 mixes with gain 1/n).
std::vector<float> sox_mono(const std::string& file) {
  int status = 0;
  const std::string raw = test::run_capture(std::string(MAMM_SOX) + " -V1 " + test::sh_quote(file) +
                                                " -t f32 -e floating-point -L -c 1 -",
                                            &status);
  EXPECT_EQ(status, 0) << "sox failed on " << file;
  std::vector<float> v(raw.size() / 4);
  std::memcpy(v.data(), raw.data(), v.size() * 4);
  return v;
}

// `sox FILE -t f32 -`: every channel, interleaved.
std::vector<float> sox_all_channels(const std::string& file) {
  int status = 0;
  const std::string raw = test::run_capture(
      std::string(MAMM_SOX) + " -V1 " + test::sh_quote(file) + " -t f32 -e floating-point -L -",
      &status);
  EXPECT_EQ(status, 0) << "sox failed on " << file;
  std::vector<float> v(raw.size() / 4);
  std::memcpy(v.data(), raw.data(), v.size() * 4);
  return v;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

// sox decodes Vorbis to 16-bit integers (ov_read), so it clips decoded values beyond full scale
// (lossy Vorbis overshoots ±1 on loud masters) and rounds to 1/32768; libsndfile (and so librosa,
// which reads through it) decodes to float and does not clip. Where sox clipped a
// channel the comparison only asks that mamm's value lies at or beyond sox's, in the same
// direction.
TEST(AudioRead, EveryFormatDecodesLikeSox) {
  if (std::string(MAMM_SOX).empty()) GTEST_SKIP() << "sox not found";
  const auto clips = shared_clips();
  if (clips.empty()) GTEST_SKIP() << "no clips under " << test::shared_data() / "audio";
  bool seen_wav = false, seen_flac = false, seen_ogg = false, seen_stereo = false;
  for (const auto& f : clips) {
    const control::AudioClip clip = control::read_audio(f.string());
    const std::vector<float> ref = sox_mono(f.string());
    const std::vector<float> all = sox_all_channels(f.string());
    ASSERT_EQ(clip.frames(), static_cast<long long>(ref.size())) << f;
    ASSERT_EQ(all.size(), ref.size() * static_cast<size_t>(clip.channels)) << f;
    double worst = 0;
    long long clipped = 0;
    for (size_t i = 0; i < ref.size(); ++i) {
      bool at_full_scale = false;
      for (int c = 0; c < clip.channels; ++c) {
        at_full_scale |=
            std::abs(all[i * static_cast<size_t>(clip.channels) + c]) >= 32767.0f / 32768;
      }
      const double ours = clip.samples[i], theirs = ref[i];
      if (at_full_scale) {
        ++clipped;
        EXPECT_GE(ours * (theirs < 0 ? -1 : 1), std::abs(theirs) - 1e-4) << f << " sample " << i;
        continue;
      }
      worst = std::max(worst, std::abs(ours - theirs));
    }
    EXPECT_LE(worst, 1e-4) << f;
    EXPECT_LE(static_cast<double>(clipped), 1e-3 * static_cast<double>(ref.size())) << f;
    std::printf(
        "[ decode   ] %-28s %d ch %6.0f Hz %8lld frames  max |libsndfile - sox| = %.3g (%lld at "
        "sox's full scale)\n",
        f.filename().string().c_str(), clip.channels, clip.sample_rate, clip.frames(), worst,
        clipped);
    const std::string x = f.extension().string();
    seen_wav |= x == ".wav", seen_flac |= x == ".flac", seen_ogg |= x == ".ogg";
    seen_stereo |= clip.channels == 2;
  }
  EXPECT_TRUE(seen_wav && seen_flac && seen_ogg && seen_stereo)
      << "expected WAV, FLAC, OGG and a stereo clip";
}

TEST(AudioRead, StereoIsMixedByAveragingAsSoxDoes) {
  AudioTempDir t;
  std::vector<int16_t> pcm;
  for (int i = 0; i < 1000; ++i) {
    pcm.push_back(static_cast<int16_t>(i * 30 - 15000));        // left: a ramp
    pcm.push_back(static_cast<int16_t>(i % 2 ? 8000 : -8000));  // right: a square
  }
  const std::string p = t.write("st.wav", wav_bytes(pcm, 8000, 2));
  const control::AudioClip clip = control::read_audio(p);
  EXPECT_EQ(clip.channels, 2);
  EXPECT_EQ(clip.sample_rate, 8000);
  ASSERT_EQ(clip.frames(), 1000);
  for (int i = 0; i < 1000; ++i) {
    const double want =
        (pcm[2 * static_cast<size_t>(i)] + pcm[2 * static_cast<size_t>(i) + 1]) / 2.0 / 32768.0;
    ASSERT_EQ(double(clip.samples[static_cast<size_t>(i)]), double(float(want))) << i;
  }
  if (!std::string(MAMM_SOX).empty()) {
    const std::vector<float> ref = sox_mono(p);
    ASSERT_EQ(ref.size(), 1000u);
    for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(clip.samples[i], ref[i], 1e-6) << i;
  }
}

TEST(AudioResample, ToneKeepsItsPhaseAmplitudeAndLength) {
  // 440 Hz at 44100 Hz down to 22050 Hz, and 16000 up to 22050: the result is the same tone
  // sampled at the new rate (no delay, no gain), ceil(n · ratio) samples long.
  for (double from : {44100.0, 16000.0, 48000.0}) {
    const size_t n = static_cast<size_t>(from * 1.5) + 7;
    std::vector<float> x(n);
    for (size_t i = 0; i < n; ++i)
      x[i] = float(0.5 * std::sin(2 * std::numbers::pi * 440 * double(i) / from));
    const std::vector<double> y = control::resample_audio(x, from, 22050);
    ASSERT_EQ(y.size(), size_t(std::ceil(double(n) * 22050 / from))) << from;
    double worst = 0;
    for (size_t i = 2000; i + 2000 < y.size(); ++i) {
      worst = std::max(
          worst, std::abs(y[i] - 0.5 * std::sin(2 * std::numbers::pi * 440 * double(i) / 22050)));
    }
    EXPECT_LT(worst, 1e-4) << from << " Hz";
  }
  const std::vector<float> same = {0.25f, -0.5f};
  EXPECT_EQ(control::resample_audio(same, 22050, 22050), (std::vector<double>{0.25, -0.5}));
  EXPECT_TRUE(control::resample_audio({}, 44100, 22050).empty());
  EXPECT_THROW(control::resample_audio(same, 1000, 22050 * 300.0), std::invalid_argument);
}

TEST(AudioLoad, FullPathIsReadResampleMfcc) {
  const auto clips = shared_clips();
  if (clips.empty()) GTEST_SKIP() << "no shared clips";
  for (const auto& f : clips) {
    if (f.filename() != "loop_tabla.flac" && f.filename() != "a11wlk01.wav") continue;
    const control::Sequence s = control::load_audio(f.string(), 30.0);
    const control::AudioClip clip = control::read_audio(f.string());
    const std::vector<double> mono = control::resample_audio(clip.samples, clip.sample_rate, 22050);
    const long long expect_samples =
        static_cast<long long>(std::ceil(double(clip.frames()) * 22050 / clip.sample_rate));
    EXPECT_EQ(static_cast<long long>(mono.size()), expect_samples);
    EXPECT_EQ(s.kind, "audio");
    EXPECT_EQ(s.fps, 30.0);
    EXPECT_EQ(s.dims(), 40);
    EXPECT_EQ(s.frames(), 1 + expect_samples / 735) << f;
    EXPECT_EQ(s.values, control::mfcc(mono)) << f;
    const control::Sequence z = control::load_audio(f.string(), 30.0, true);
    EXPECT_NEAR(z.values.col(3).mean(), 0.0, 1e-9);
    EXPECT_NEAR(z.values.col(3).squaredNorm() / z.frames(), 1.0, 1e-9);
    const control::Sequence s24 = control::load_audio(f.string(), 24.0);
    EXPECT_EQ(s24.frames(), 1 + expect_samples / 919);  // round(22050 / 24) = 919
    EXPECT_EQ(s24.fps, 24.0);
  }
}

TEST(AudioRead, RangeDecodesOnlyThoseSecondsAndMatchesTheWholeDecode) {
  const auto clips = shared_clips();
  if (clips.empty()) GTEST_SKIP() << "no shared clips";
  int checked = 0;
  for (const auto& f : clips) {
    const control::AudioClip whole = control::read_audio(f.string());
    if (whole.seconds() < 2.0) continue;
    const double start = 0.5, end = std::min(whole.seconds() - 0.25, 1.75);
    const control::AudioClip part = control::read_audio(f.string(), start, end);
    const long long first = static_cast<long long>(std::floor(start * whole.sample_rate));
    const long long last = static_cast<long long>(std::ceil(end * whole.sample_rate));
    ASSERT_EQ(part.frames(), last - first) << f;
    EXPECT_DOUBLE_EQ(part.start_seconds, static_cast<double>(first) / whole.sample_rate);
    // Seeking is sample-exact for PCM and FLAC; Vorbis decodes a seek from the preceding page,
    // which can differ from the continuous decode in the last bits.
    const bool lossy = f.extension() == ".ogg";
    double worst = 0;
    for (long long i = 0; i < part.frames(); ++i) {
      worst = std::max(worst, std::abs(double(part.samples[size_t(i)]) -
                                       double(whole.samples[size_t(first + i)])));
    }
    EXPECT_LE(worst, lossy ? 1e-4 : 0.0) << f;
    // An end past the audio ends with it.
    EXPECT_EQ(control::read_audio(f.string(), start, 1e6).frames(), whole.frames() - first) << f;
    ++checked;
  }
  EXPECT_GE(checked, 3);
  const std::string f = clips.front().string();
  EXPECT_EQ(
      audio_error_of([&] {
        control::read_audio(f, 1e5);
      }).rfind(f + ": the range from 100000.0 s starts at or after the end of the audio (", 0),
      0)
      << audio_error_of([&] { control::read_audio(f, 1e5); });
  EXPECT_THROW(control::read_audio(f, 2.0, 1.0), std::invalid_argument);
  EXPECT_THROW(control::read_audio(f, -1.0), std::invalid_argument);
  // The MFCC of a range: frame t centred at start + t / fps, as the whole file's frame start*fps +
  // t away from the edges (librosa-style centred frames see the cut only within a window).
  const std::string music = (test::shared_data() / "audio/music/loop_tabla.flac").string();
  const control::Sequence all = control::load_audio(music, 30.0);
  const control::Sequence cut = control::load_audio(music, 30.0, false, 2.0, 6.0);
  EXPECT_EQ(cut.frames(), 1 + static_cast<int>(4.0 * 22050) / 735);
  const Eigen::MatrixXd inner = cut.values.middleRows(5, cut.frames() - 10) -
                                all.values.middleRows(60 + 5, cut.frames() - 10);
  EXPECT_LT(inner.cwiseAbs().maxCoeff(), 0.5) << "largest difference away from the cut";
}

// ---------------------------------------------------------------------------------------------
// Bad files: exact texts, "FILE: message".

TEST(AudioErrors, MissingDirectoryEmptyAndGarbage) {
  AudioTempDir t;
  const std::string missing = t.path("nope.wav");
  EXPECT_EQ(audio_error_of([&] { control::read_audio(missing); }),
            missing + ": cannot open: No such file or directory");
  const std::string dir = t.path("");
  EXPECT_EQ(audio_error_of([&] { control::read_audio(dir); }),
            dir + ": cannot open: not a regular file");
  const std::string empty = t.write("empty.wav", "");
  EXPECT_EQ(audio_error_of([&] { control::read_audio(empty); }),
            empty + ": empty file (0 bytes; expected WAV, FLAC or OGG audio)");
  std::string junk;
  for (int i = 0; i < 5000; ++i) junk.push_back(static_cast<char>((i * 7919 + 13) % 251));
  for (const char* name : {"junk.wav", "junk.flac", "junk.ogg"}) {
    const std::string p = t.write(name, junk);
    EXPECT_EQ(audio_error_of([&] { control::read_audio(p); }),
              p + ": not an audio file that can be read (expected WAV, FLAC or OGG/Vorbis)");
  }
  const std::string text = t.write("notes.wav", "these are my notes, not audio\n");
  EXPECT_EQ(audio_error_of([&] { control::read_audio(text); }),
            text + ": not an audio file that can be read (expected WAV, FLAC or OGG/Vorbis)");
}

TEST(AudioErrors, ZeroLengthAndHeaderOnly) {
  AudioTempDir t;
  const std::string zero = t.write("zero.wav", wav_bytes({}, 22050, 1));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(zero); }),
            zero + ": no audio samples (the header declares 0 frames)");
  const std::string cut = t.write("cut.wav", wav_bytes({1, 2, 3, 4}, 22050, 1).substr(0, 30));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(cut); }),
            cut + ": cannot decode audio: Error in WAV file. No 'data' chunk marker.");
}

TEST(AudioErrors, TruncatedWavFlacAndOgg) {
  AudioTempDir t;
  const std::vector<int16_t> pcm(1000, 1234);
  const std::string full = wav_bytes(pcm, 22050, 1);
  const std::string w = t.write("trunc.wav", full.substr(0, 44 + 1000));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(w); }),
            w + ": truncated or corrupt: the WAV header declares 2000 bytes of sample data, but "
                "only 1000 follow it");
  const std::string hdr = t.write("header_only.wav", full.substr(0, 44));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(hdr); }),
            hdr +
                ": truncated or corrupt: the WAV header declares 2000 bytes of sample data, but "
                "only 0 follow it");
  const auto flac = test::shared_data() / "audio/music/loop_tabla.flac";
  const auto ogg = test::shared_data() / "audio/music/lmms_909beat01.ogg";
  if (!std::filesystem::exists(flac) || !std::filesystem::exists(ogg))
    GTEST_SKIP() << "no shared clips";
  const std::string f = t.write("trunc.flac", slurp(flac.string()).substr(0, 30000));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(f); }),
            f + ": truncated or corrupt: decoding failed after 0 of the 470723 frames the header "
                "declares (flac decoder lost sync)");
  const std::string o = t.write("trunc.ogg", slurp(ogg.string()).substr(0, 20000));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(o); }),
            o + ": truncated or corrupt: the file does not record its length (an Ogg stream "
                "missing its final page?)");
}

TEST(AudioErrors, HugeHeaders) {
  AudioTempDir t;
  const std::vector<int16_t> pcm(1000, 1234);
  // A data chunk claiming 4 GB (27 hours at 22050 Hz) on a 2 KB file: refused before any decoding.
  const std::string huge = t.write("huge_data.wav", wav_bytes(pcm, 22050, 1, 0xFFFFFFF0LL));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(huge); }),
            huge +
                ": truncated or corrupt: the WAV header declares 4294967280 bytes of sample data, "
                "but only 2000 follow it");
  const std::string rate = t.write("huge_rate.wav", wav_bytes(pcm, 0x7FFFFFFF, 1));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(rate); }),
            rate + ": sample rate 2147483647 Hz is outside the supported 1000 to 768000 Hz");
  const std::string low = t.write("low_rate.wav", wav_bytes(pcm, 50, 1));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(low); }),
            low + ": sample rate 50 Hz is outside the supported 1000 to 768000 Hz");
  const std::string chans = t.write("huge_channels.wav", wav_bytes(pcm, 22050, 2000));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(chans); }),
            chans + ": cannot decode audio: Too many channels specified.");
}

TEST(AudioErrors, LongerThanAnHourIsRefusedFromTheHeader) {
  // A real, consistent file: 3601 s of 16-bit silence at 1000 Hz (7.2 MB).
  AudioTempDir t;
  const std::string p = t.write("long.wav", wav_bytes(std::vector<int16_t>(3601000, 0), 1000, 1));
  EXPECT_EQ(audio_error_of([&] { control::read_audio(p); }),
            p + ": too long: 3601.0 s of audio (3601000 frames at 1000 Hz), the limit is 3600.0 s");
  EXPECT_EQ(audio_error_of([&] { control::load_audio(p, 30.0); }),
            p + ": too long: 3601.0 s of audio (3601000 frames at 1000 Hz), the limit is 3600.0 s");
  const std::string ok = t.write("hour.wav", wav_bytes(std::vector<int16_t>(3600000, 0), 1000, 1));
  EXPECT_EQ(control::read_audio(ok).frames(), 3600000);
}

#else

TEST(AudioRead, ThisBuildHasNoAudioSupport) {
  EXPECT_FALSE(control::audio_supported());
  EXPECT_EQ(
      audio_error_of([] { control::read_audio("x.wav"); }),
      "x.wav: cannot read audio: this build has no audio support (install libsndfile1-dev and "
      "libsoxr-dev, then reconfigure)");
}

#endif
