// control::read_audio (libsndfile: WAV, FLAC, OGG/Vorbis and whatever else it recognises) on
// arbitrary bytes: the header checks (rate, channels, length limits, truncation) must turn every
// bad file into io::IoError, and a clip it returns holds exactly the frames it says.
#include <cmath>

#include "fuzz_util.hpp"
#include "mamm/control/audio.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("audio", ".wav");
  const std::string& path = file.write(data, size);
  control::AudioClip clip;
  if (!fuzz::expect_success_or_io_error([&] { clip = control::read_audio(path); })) return 0;
  if (clip.frames() < 1 || clip.frames() > control::kMaxAudioFrames)
    fuzz::fail("read_audio: bad frame count");
  if (clip.sample_rate < control::kMinAudioRate || clip.sample_rate > control::kMaxAudioRate) {
    fuzz::fail("read_audio: rate outside the accepted range");
  }
  if (clip.seconds() > control::kMaxAudioSeconds)
    fuzz::fail("read_audio: longer than kMaxAudioSeconds");
  if (clip.channels < 1) fuzz::fail("read_audio: no channels");
  return 0;
}
