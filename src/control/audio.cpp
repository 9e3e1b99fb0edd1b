#include "mamm/control/audio.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "mamm/control/load.hpp"
#include "mamm/io/error.hpp"

#if MAMM_WITH_AUDIO
#include <sndfile.h>
#include <soxr.h>
#endif

namespace mamm::control {
namespace {

using io::IoError;

#if MAMM_WITH_AUDIO

// "3600 s" style figures without trailing noise.
std::string fmt_seconds(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

uint32_t le32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}

// libsndfile silently shortens a RIFF/WAVE file whose 'data' chunk claims more bytes than the file
// holds; we refuse it instead (a truncated download, or a corrupt or hostile header). The size
// 0xFFFFFFFF is the streaming convention for "unknown" and is left to libsndfile.
void check_wave_data_chunk(const std::string& path, long long file_size) {
  std::ifstream in(path, std::ios::binary);
  unsigned char head[12];
  if (!in.read(reinterpret_cast<char*>(head), 12)) return;
  if (std::memcmp(head, "RIFF", 4) != 0 || std::memcmp(head + 8, "WAVE", 4) != 0) return;
  long long offset = 12;
  for (int guard = 0; guard < 10000 && offset + 8 <= file_size; ++guard) {
    unsigned char chunk[8];
    in.seekg(offset);
    if (!in.read(reinterpret_cast<char*>(chunk), 8)) return;
    const long long size = le32(chunk + 4);
    if (std::memcmp(chunk, "data", 4) == 0) {
      const long long avail = file_size - offset - 8;
      if (size != 0xFFFFFFFFLL && size > avail) {
        throw IoError(path, 0,
                      "truncated or corrupt: the WAV header declares " + std::to_string(size) +
                          " bytes of sample data, but only " + std::to_string(avail) +
                          " follow it");
      }
      return;
    }
    offset += 8 + size + (size & 1);
  }
}

// libsndfile's message without its "Error : " prefix and final full stop.
std::string plain_message(const char* text) {
  std::string m = text ? text : "unknown error";
  if (m.rfind("Error : ", 0) == 0) m.erase(0, 8);
  if (!m.empty() && m.back() == '.') m.pop_back();
  return m;
}

struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};

#endif  // MAMM_WITH_AUDIO

}  // namespace

#if MAMM_WITH_AUDIO

bool audio_supported() { return true; }

AudioClip read_audio(const std::string& path, double start_seconds, double end_seconds) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw IoError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw IoError(path, 0, "cannot open: not a regular file");
  const long long file_size = static_cast<long long>(st.st_size);
  if (file_size == 0)
    throw IoError(path, 0, "empty file (0 bytes; expected WAV, FLAC or OGG audio)");
  check_wave_data_chunk(path, file_size);

  SF_INFO info{};
  std::unique_ptr<SNDFILE, SndfileCloser> file(sf_open(path.c_str(), SFM_READ, &info));
  if (!file) {
    const int code = sf_error(nullptr);
    if (code == SF_ERR_UNRECOGNISED_FORMAT) {
      throw IoError(path, 0,
                    "not an audio file that can be read (expected WAV, FLAC or OGG/Vorbis)");
    }
    throw IoError(path, 0, std::string("cannot decode audio: ") + sf_error_number(code));
  }
  const double rate = info.samplerate;
  if (rate < kMinAudioRate || rate > kMaxAudioRate) {
    throw IoError(path, 0,
                  "sample rate " + std::to_string(info.samplerate) +
                      " Hz is outside the supported " +
                      std::to_string(static_cast<int>(kMinAudioRate)) + " to " +
                      std::to_string(static_cast<int>(kMaxAudioRate)) + " Hz");
  }
  const int channels = info.channels;
  if (channels < 1) throw IoError(path, 0, "the header declares no channels");
  const long long max_frames = static_cast<long long>(kMaxAudioSeconds * rate);
  // libsndfile reports SF_COUNT_MAX when a file does not record its length: an Ogg stream cut
  // short (its final page, which holds the length, is missing).
  if (info.frames == SF_COUNT_MAX) {
    throw IoError(path, 0,
                  "truncated or corrupt: the file does not record its length (an Ogg stream "
                  "missing its final page?)");
  }
  if (info.frames > max_frames) {
    throw IoError(path, 0,
                  "too long: " + fmt_seconds(static_cast<double>(info.frames) / rate) +
                      " of audio (" + std::to_string(info.frames) + " frames at " +
                      std::to_string(info.samplerate) + " Hz), the limit is " +
                      fmt_seconds(kMaxAudioSeconds));
  }
  if (info.frames > kMaxAudioFrames) {
    throw IoError(path, 0,
                  "too long: " + std::to_string(info.frames) + " frames (" +
                      fmt_seconds(static_cast<double>(info.frames) / rate) + " at " +
                      std::to_string(info.samplerate) + " Hz), the limit is " +
                      std::to_string(kMaxAudioFrames) + " frames (one hour at 48 kHz)");
  }
  if (info.frames <= 0) throw IoError(path, 0, "no audio samples (the header declares 0 frames)");

  // The frames of [start_seconds, end_seconds): seek to the first, read up to the last.
  if (!(start_seconds >= 0.0) || !(end_seconds > start_seconds)) {
    throw std::invalid_argument("read_audio: the range must have 0 <= start < end");
  }
  const sf_count_t first = static_cast<sf_count_t>(std::floor(start_seconds * rate));
  const sf_count_t last =
      std::isinf(end_seconds)
          ? info.frames
          : std::min<sf_count_t>(info.frames,
                                 static_cast<sf_count_t>(std::ceil(end_seconds * rate)));
  if (first >= info.frames || last <= first) {
    throw IoError(path, 0,
                  "the range from " + fmt_seconds(start_seconds) +
                      " starts at or after the end of the audio (" +
                      fmt_seconds(static_cast<double>(info.frames) / rate) + ")");
  }
  if (first > 0 && sf_seek(file.get(), first, SEEK_SET) != first) {
    throw IoError(path, 0,
                  "cannot seek to " + fmt_seconds(start_seconds) + " (" +
                      plain_message(sf_strerror(file.get())) + ")");
  }
  const sf_count_t wanted = last - first;

  AudioClip clip;
  clip.sample_rate = rate;
  clip.channels = channels;
  clip.start_seconds = static_cast<double>(first) / rate;
  clip.samples.reserve(static_cast<size_t>(wanted));
  constexpr sf_count_t kBlock = 65536;
  std::vector<float> block(static_cast<size_t>(kBlock) * static_cast<size_t>(channels));
  const double inv = 1.0 / channels;
  for (;;) {
    const sf_count_t got = sf_readf_float(file.get(), block.data(),
                                          std::min<sf_count_t>(kBlock, wanted - clip.frames()));
    if (sf_error(file.get()) != SF_ERR_NO_ERROR) {
      throw IoError(path, 0,
                    "truncated or corrupt: decoding failed after " +
                        std::to_string(first + clip.frames()) + " of the " +
                        std::to_string(info.frames) + " frames the header declares (" +
                        plain_message(sf_strerror(file.get())) + ")");
    }
    if (got <= 0) break;
    for (sf_count_t i = 0; i < got; ++i) {
      double sum = 0.0;
      for (int c = 0; c < channels; ++c) sum += block[static_cast<size_t>(i * channels + c)];
      clip.samples.push_back(static_cast<float>(channels == 1 ? sum : sum * inv));
    }
    if (clip.frames() >= wanted) break;
  }
  if (clip.samples.empty()) throw IoError(path, 0, "no audio samples could be decoded");
  if (clip.frames() < wanted) {
    throw IoError(path, 0,
                  "truncated: decoded " + std::to_string(first + clip.frames()) + " of the " +
                      std::to_string(info.frames) + " frames the header declares");
  }
  return clip;
}

std::vector<double> resample_audio(const std::vector<float>& samples, double from_rate,
                                   double to_rate) {
  if (!(from_rate > 0 && to_rate > 0) || !std::isfinite(from_rate) || !std::isfinite(to_rate)) {
    throw std::invalid_argument("resample_audio: rates must be positive numbers of Hz");
  }
  if (from_rate == to_rate || samples.empty())
    return std::vector<double>(samples.begin(), samples.end());
  const double ratio = to_rate / from_rate;
  if (!(ratio >= 1.0 / 256.0 && ratio <= 256.0)) {
    throw std::invalid_argument("resample_audio: the ratio " + std::to_string(ratio) +
                                " lies outside [1/256, 256]");
  }
  const size_t want = static_cast<size_t>(std::ceil(static_cast<double>(samples.size()) * ratio));
  // librosa's default resampler (res_type "soxr_hq"): libsoxr's high quality, linear phase, with
  // the filter delay removed; one thread, so the output does not depend on the machine.
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT64_I);
  const soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
  const soxr_runtime_spec_t runtime = soxr_runtime_spec(1);
  std::vector<double> out(want + 1, 0.0);
  size_t done = 0;
  const soxr_error_t err =
      soxr_oneshot(from_rate, to_rate, 1, samples.data(), samples.size(), nullptr, out.data(),
                   out.size(), &done, &io, &quality, &runtime);
  if (err != nullptr) throw std::runtime_error(std::string("resample_audio: ") + err);
  out.resize(want);  // zero-pads should the converter give fewer (soxr gives round(size * ratio))
  return out;
}

#else  // !MAMM_WITH_AUDIO

bool audio_supported() { return false; }

AudioClip read_audio(const std::string& path, double, double) {
  throw IoError(path, 0,
                "cannot read audio: this build has no audio support (install libsndfile1-dev and "
                "libsoxr-dev, then reconfigure)");
}

std::vector<double> resample_audio(const std::vector<float>&, double, double) {
  throw std::runtime_error(
      "resample_audio: this build has no audio support (install libsoxr-dev, then "
      "reconfigure)");
}

#endif  // MAMM_WITH_AUDIO

Sequence load_audio(const std::string& path, const MfccOptions& options, double start_seconds,
                    double end_seconds) {
  const std::string why = options.validate();
  if (!why.empty()) throw std::invalid_argument("MFCC options: " + why);
  const AudioClip clip = read_audio(path, start_seconds, end_seconds);
  const std::vector<double> mono =
      resample_audio(clip.samples, clip.sample_rate, options.sample_rate);
  const long long frames = 1 + static_cast<long long>(mono.size()) / options.hop();
  if (frames > kMaxControlFrames) {
    throw IoError(
        path, 0,
        "more than " + std::to_string(kMaxControlFrames) + " MFCC frames (the control limit)");
  }
  Sequence s;
  s.values = mfcc(mono, options);
  s.fps = options.fps;
  s.kind = "audio";
  return s;
}

Sequence load_audio(const std::string& path, double fps, bool standardize, double start_seconds,
                    double end_seconds) {
  MfccOptions o;
  o.fps = fps;
  o.standardize = standardize;
  return load_audio(path, o, start_seconds, end_seconds);
}

}  // namespace mamm::control
