// read_audio decodes a range of 10 s or more in two halves at once (src/control/audio.cpp): the
// samples must be exactly those of one continuous decode, on a known signal and on every shared
// clip long enough (WAV, FLAC and Ogg/Vorbis), and a range must still read its own frames.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "audio_test_util.hpp"
#include "mamm/control/audio.hpp"
#include "test_data.hpp"

#if MAMM_WITH_AUDIO && MAMM_TEST_SNDFILE
#include <sndfile.h>

using namespace mamm;

namespace {

/// One continuous decode of the whole file with libsndfile, mixed down as read_audio does.
std::vector<float> sequential_mono(const std::string& path) {
  SF_INFO info{};
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (f == nullptr) return {};
  std::vector<float> all(static_cast<size_t>(info.frames) * static_cast<size_t>(info.channels));
  const sf_count_t got = sf_readf_float(f, all.data(), info.frames);
  sf_close(f);
  std::vector<float> mono(static_cast<size_t>(got));
  const double inv = 1.0 / info.channels;
  for (sf_count_t i = 0; i < got; ++i) {
    double sum = 0.0;
    for (int c = 0; c < info.channels; ++c) sum += all[static_cast<size_t>(i * info.channels + c)];
    mono[static_cast<size_t>(i)] = static_cast<float>(info.channels == 1 ? sum : sum * inv);
  }
  return mono;
}

}  // namespace

TEST(AudioSplit, KnownStereoSignalDecodesExactly) {
  // 12 s of stereo at 22050 Hz (a ramp left, a square right): split at frame 131072.
  test::AudioTempDir t;
  const int n = 12 * 22050;
  std::vector<int16_t> pcm;
  for (int i = 0; i < n; ++i) {
    pcm.push_back(static_cast<int16_t>((i * 37) % 60000 - 30000));
    pcm.push_back(static_cast<int16_t>((i / 50) % 2 ? 9000 : -9000));
  }
  const std::string p = t.write("long.wav", test::wav_bytes(pcm, 22050, 2));
  const control::AudioClip clip = control::read_audio(p);
  ASSERT_EQ(clip.frames(), n);
  for (int i = 0; i < n; ++i) {
    const double want =
        (pcm[2 * static_cast<size_t>(i)] + pcm[2 * static_cast<size_t>(i) + 1]) / 2.0 / 32768.0;
    ASSERT_EQ(double(clip.samples[static_cast<size_t>(i)]), double(float(want))) << "frame " << i;
  }
  // A range of 11 s starting at 0.5 s: its own frames, exactly.
  const control::AudioClip part = control::read_audio(p, 0.5, 11.5);
  const int first = static_cast<int>(std::floor(0.5 * 22050));
  ASSERT_EQ(part.frames(), static_cast<long long>(std::ceil(11.5 * 22050)) - first);
  for (long long i = 0; i < part.frames(); ++i)
    ASSERT_EQ(part.samples[static_cast<size_t>(i)], clip.samples[static_cast<size_t>(first + i)]);
}

TEST(AudioSplit, EverySharedClipDecodesAsOneContinuousDecode) {
  const auto dir = test::shared_data() / "audio";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no shared clips";
  int checked = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string x = e.path().extension().string();
    if (!e.is_regular_file() || (x != ".wav" && x != ".flac" && x != ".ogg")) continue;
    const control::AudioClip clip = control::read_audio(e.path().string());
    if (clip.seconds() < 10.0) continue;  // one thread: nothing split
    const std::vector<float> ref = sequential_mono(e.path().string());
    ASSERT_EQ(clip.frames(), static_cast<long long>(ref.size())) << e.path();
    long long differ = 0;
    for (size_t i = 0; i < ref.size(); ++i) differ += clip.samples[i] != ref[i] ? 1 : 0;
    EXPECT_EQ(differ, 0) << e.path();
    std::printf("[ split    ] %-28s %.1f s: %lld of %zu samples differ from one decode\n",
                e.path().filename().string().c_str(), clip.seconds(), differ, ref.size());
    ++checked;
  }
  EXPECT_GE(checked, 1);
}

#endif
