// Audio controls: WAV, FLAC and OGG/Vorbis files read through libsndfile, mixed to mono, resampled
// with libsoxr (SOXR_HQ, librosa's default resampler) to 22050 Hz, and turned into 40 MFCC per
// motion frame (mfcc.hpp). Every failure throws io::IoError "FILE: message".
//
// Built only when libsndfile and libsoxr were found (MAMM_WITH_AUDIO is then 1); without
// them the functions here throw io::IoError saying so, and mfcc.hpp still works.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "mamm/control/mfcc.hpp"
#include "mamm/control/sequence.hpp"

namespace mamm::control {

/// Longest audio accepted, in seconds (one hour), checked from the file's header before decoding.
inline constexpr double kMaxAudioSeconds = 3600.0;
/// Most frames accepted (one hour at 48 kHz; 690 MB of mono samples), checked likewise: files at
/// higher rates get proportionally less than an hour.
inline constexpr long long kMaxAudioFrames = 172800000;
/// Sample rates accepted, in Hz.
inline constexpr double kMinAudioRate = 1000.0;
inline constexpr double kMaxAudioRate = 768000.0;

/// Whether this build can read audio files (libsndfile and libsoxr were found).
bool audio_supported();

/// A decoded audio file, mixed to mono.
struct AudioClip {
  std::vector<float>
      samples;             ///< #frames mono samples, nominally in [-1, 1]: the mean of the channels
  double sample_rate = 0;  ///< Hz, as in the file
  int channels = 0;        ///< channels in the file (before the mix)
  double start_seconds = 0;  ///< time of the first sample in the file (a range's start)

  long long frames() const { return static_cast<long long>(samples.size()); }
  double seconds() const {
    return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0.0;
  }
};

/// Reads a WAV, FLAC or OGG/Vorbis file (any format libsndfile reads) and averages its channels
/// (as `sox FILE -c 1` does). Throws io::IoError for a file that cannot be opened, is empty, is
/// not audio, holds no samples, is longer than kMaxAudioSeconds or kMaxAudioFrames, has a rate
/// outside [kMinAudioRate, kMaxAudioRate], is truncated (fewer samples than its header declares) or
/// fails to decode. With a range, only the samples of [start_seconds, end_seconds) are decoded
/// (the file is seeked to the first): the range must have 0 <= start < end (else
/// std::invalid_argument) and start inside the audio (else io::IoError); an end past the audio
/// ends with it.
AudioClip read_audio(const std::string& path, double start_seconds = 0.0,
                     double end_seconds = std::numeric_limits<double>::infinity());

/// `samples` at `from_rate` Hz resampled to `to_rate` Hz with libsoxr's SOXR_HQ converter
/// (librosa's default res_type "soxr_hq": linear-phase band-limited filter, 95 % passband, delay
/// removed; one thread, so the output is the same on every machine):
/// ceil(size · to / from) samples, as librosa.resample returns. The same rates return the input
/// unchanged (widened to double). Throws std::invalid_argument for rates whose ratio lies outside
/// [1/256, 256], or std::runtime_error when the converter fails.
std::vector<double> resample_audio(const std::vector<float>& samples, double from_rate,
                                   double to_rate);

/// An audio control: read_audio (of the range, when given), resample_audio to
/// options.sample_rate, then mfcc(). Kind "audio", #frames by #n_mfcc at options.fps, frame t
/// centred at start + t / fps seconds. Throws io::IoError.
Sequence load_audio(const std::string& path, const MfccOptions& options, double start_seconds = 0.0,
                    double end_seconds = std::numeric_limits<double>::infinity());

/// An audio control with the default MFCC options (40 MFCC of the 22050 Hz mono mix) at `fps`,
/// each coefficient standardised over time when `standardize` is set.
Sequence load_audio(const std::string& path, double fps, bool standardize = false,
                    double start_seconds = 0.0,
                    double end_seconds = std::numeric_limits<double>::infinity());

}  // namespace mamm::control
