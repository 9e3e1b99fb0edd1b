// MFCC features of mono audio, computed the way librosa 0.10's `librosa.feature.mfcc` does with its
// defaults (ALGORITHM.md §6), at a hop that gives one frame per motion frame.
//
// Steps, each as librosa documents it:
//   1. STFT: periodic Hann window of n_fft samples, frames centred on t·hop (the signal is padded
//      with n_fft/2 zeros at both ends, librosa 0.10's pad_mode 'constant'); 1 + len/hop frames.
//   2. Power spectrum |STFT|², n_fft/2 + 1 bins from 0 Hz to Nyquist.
//   3. Mel power: n_mels triangular filters on the Slaney mel scale (linear below 1000 Hz, log
//      above; librosa's htk=False) from fmin to fmax, each scaled by 2 / (f[i+2] − f[i]) (Slaney
//      area normalisation, librosa's norm='slaney').
//   4. power_to_db: 10·log10(max(1e-10, S)) with ref 1, then clipped to (global max − top_db).
//   5. Orthonormal DCT-II along the mel axis, keeping the first n_mfcc coefficients.
// Optionally each coefficient is then standardised over time (zero mean, unit variance).
// tools/mfcc_reference.py implements the same steps in numpy; the tests compare the two.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mamm::control {

/// MFCC settings. The defaults are librosa 0.10's, except the hop, which follows `fps`.
struct MfccOptions {
  int n_mfcc = 40;             ///< coefficients kept after the DCT; default 40
  int n_fft = 2048;            ///< FFT and window length in samples (even); default 2048
  int n_mels = 128;            ///< mel bands; default 128
  double sample_rate = 22050;  ///< rate of the input samples in Hz; default 22050
  double fps = 30;  ///< MFCC frames per second: hop = round(sample_rate / fps); default 30
  double fmin = 0;  ///< lowest mel band edge in Hz; default 0
  double fmax =
      -1;  ///< highest mel band edge in Hz, ≤ 0 means sample_rate / 2; default -1 (Nyquist)
  double top_db = 80;  ///< dB range kept below the loudest mel cell; ≤ 0 keeps all; default 80
  bool standardize =
      false;  ///< standardise each coefficient over time (zero mean, unit variance); default false
  /// Threads for the STFT frames (fixed chunks of 64 frames), 0 to 64; 0 = one per core, at most
  /// 8. The features are bit-identical for any count. Default 0.
  int threads = 0;

  /// Samples between frames: round(sample_rate / fps) (735 for 30 fps at 22050 Hz).
  int hop() const;
  /// fmax, or sample_rate / 2 when fmax ≤ 0.
  double upper_hz() const;
  /// "" when the options are usable, else what is wrong (e.g. "n_fft must be even and at least
  /// 16").
  std::string validate() const;
};

/// Hz to mel on the Slaney scale (librosa's hz_to_mel, htk=False): f / (200/3) below 1000 Hz,
/// 15 + ln(f / 1000) / (ln(6.4) / 27) above.
double hz_to_mel(double hz);
/// The inverse of hz_to_mel.
double mel_to_hz(double mel);

/// The Slaney-normalised mel filterbank (librosa.filters.mel with htk=False, norm='slaney'):
/// #n_mels by #(n_fft/2 + 1) weights, rows are bands, columns FFT bins (bin k is k·sr/n_fft Hz).
Eigen::MatrixXd mel_filterbank(const MfccOptions& options);

/// The mel power spectrogram (librosa.feature.melspectrogram, power 2, centred zero-padded STFT):
/// #frames by #n_mels, frames = 1 + floor(samples.size() / hop). Throws std::invalid_argument when
/// the options do not validate or a sample is not finite.
Eigen::MatrixXd mel_power(const std::vector<double>& samples, const MfccOptions& options);

/// MFCC of mono samples at options.sample_rate: #frames by #n_mfcc, frames = 1 + floor(len / hop)
/// (frame t is centred on sample t·hop, i.e. at t / fps seconds). Empty input gives one frame (of
/// silence). Throws std::invalid_argument when the options do not validate or a sample is not
/// finite.
Eigen::MatrixXd mfcc(const std::vector<double>& samples, const MfccOptions& options = {});

/// Standardises each column in place (zero mean, unit population variance); a constant column
/// becomes all zeros.
void standardize_columns(Eigen::MatrixXd& values);

}  // namespace mamm::control
