#include "mamm/control/mfcc.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <unsupported/Eigen/FFT>

#include "parallel/workers.hpp"

namespace mamm::control {
namespace {

// Slaney mel scale (librosa.hz_to_mel with htk=False): linear below 1000 Hz, logarithmic above.
constexpr double kFSp = 200.0 / 3.0;             // Hz per mel in the linear part
constexpr double kMinLogHz = 1000.0;             // where the log part starts
constexpr double kMinLogMel = kMinLogHz / kFSp;  // 15 mel
const double kLogStep = std::log(6.4) / 27.0;    // mel step of the log part

// numpy.linspace(start, stop, num): start + i·step, the last value exactly `stop`.
std::vector<double> linspace(double start, double stop, int num) {
  std::vector<double> v(static_cast<size_t>(num));
  const double step = num > 1 ? (stop - start) / (num - 1) : 0.0;
  for (int i = 0; i < num; ++i) v[static_cast<size_t>(i)] = start + i * step;
  if (num > 1) v.back() = stop;
  return v;
}

// Rows of the filterbank with their nonzero column range [first, last).
struct Bands {
  Eigen::MatrixXd weights;  // #n_mels by #bins
  std::vector<Eigen::Index> first, last;
};

Bands make_bands(const MfccOptions& o) {
  Bands b;
  b.weights = mel_filterbank(o);
  const Eigen::Index bins = b.weights.cols();
  for (Eigen::Index i = 0; i < b.weights.rows(); ++i) {
    Eigen::Index lo = 0, hi = bins;
    while (lo < bins && b.weights(i, lo) == 0.0) ++lo;
    while (hi > lo && b.weights(i, hi - 1) == 0.0) --hi;
    b.first.push_back(lo);
    b.last.push_back(hi);
  }
  return b;
}

void check_options(const MfccOptions& o) {
  const std::string why = o.validate();
  if (!why.empty()) throw std::invalid_argument("MFCC options: " + why);
}

}  // namespace

int MfccOptions::hop() const {
  const double h = std::round(sample_rate / fps);
  return std::isfinite(h) && h >= 1 && h <= 1e9 ? static_cast<int>(h) : 0;
}

double MfccOptions::upper_hz() const { return fmax > 0 ? fmax : sample_rate / 2; }

std::string MfccOptions::validate() const {
  if (!(std::isfinite(sample_rate) && sample_rate > 0))
    return "sample_rate must be a positive number of Hz";
  if (!(std::isfinite(fps) && fps > 0)) return "fps must be a positive number";
  if (hop() < 1) return "the hop round(sample_rate / fps) must be at least one sample";
  if (n_fft < 16 || n_fft > 65536 || n_fft % 2 != 0) return "n_fft must be even, from 16 to 65536";
  if (n_mels < 1 || n_mels > n_fft / 2 + 1) return "n_mels must be from 1 to n_fft / 2 + 1";
  if (n_mfcc < 1 || n_mfcc > n_mels) return "n_mfcc must be from 1 to n_mels";
  if (!(std::isfinite(fmin) && fmin >= 0)) return "fmin must be 0 Hz or more";
  if (!std::isfinite(fmax)) return "fmax must be a number (0 or less for the Nyquist frequency)";
  if (upper_hz() > sample_rate / 2)
    return "fmax must not exceed the Nyquist frequency sample_rate / 2";
  if (!(fmin < upper_hz())) return "fmin must be below fmax";
  if (!std::isfinite(top_db)) return "top_db must be a number (0 or less keeps the full range)";
  if (threads < 0 || threads > 64) return "threads must be from 0 (one per core) to 64";
  return "";
}

double hz_to_mel(double hz) {
  if (hz >= kMinLogHz) return kMinLogMel + std::log(hz / kMinLogHz) / kLogStep;
  return hz / kFSp;
}

double mel_to_hz(double mel) {
  if (mel >= kMinLogMel) return kMinLogHz * std::exp(kLogStep * (mel - kMinLogMel));
  return kFSp * mel;
}

Eigen::MatrixXd mel_filterbank(const MfccOptions& o) {
  check_options(o);
  const int bins = o.n_fft / 2 + 1;
  std::vector<double> mel_f = linspace(hz_to_mel(o.fmin), hz_to_mel(o.upper_hz()), o.n_mels + 2);
  for (double& m : mel_f) m = mel_to_hz(m);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(o.n_mels, bins);
  for (int i = 0; i < o.n_mels; ++i) {
    const size_t u = static_cast<size_t>(i);
    const double d0 = mel_f[u + 1] - mel_f[u], d1 = mel_f[u + 2] - mel_f[u + 1];
    const double enorm = 2.0 / (mel_f[u + 2] - mel_f[u]);  // Slaney area normalisation
    for (int k = 0; k < bins; ++k) {
      const double f = k * o.sample_rate / o.n_fft;
      const double lower = (f - mel_f[u]) / d0;      // rising slope
      const double upper = (mel_f[u + 2] - f) / d1;  // falling slope
      w(i, k) = std::max(0.0, std::min(lower, upper)) * enorm;
    }
  }
  return w;
}

Eigen::MatrixXd mel_power(const std::vector<double>& samples, const MfccOptions& o) {
  check_options(o);
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!std::isfinite(samples[i])) {
      throw std::invalid_argument("MFCC input: sample " + std::to_string(i) + " is not finite");
    }
  }
  const Bands bands = make_bands(o);
  const long long n = static_cast<long long>(samples.size());
  const long long hop = o.hop(), nfft = o.n_fft, half = nfft / 2;
  const long long frames = 1 + n / hop;
  // Periodic Hann (scipy.signal.get_window('hann', n_fft, fftbins=True)).
  std::vector<double> window(static_cast<size_t>(nfft));
  for (long long i = 0; i < nfft; ++i) {
    window[static_cast<size_t>(i)] =
        0.5 -
        0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(nfft));
  }
  Eigen::MatrixXd mel(frames, o.n_mels);
  // Each frame on its own: by fixed chunks of 64 frames on the pool's threads, one FFT (kissfft
  // keeps its plan in the object) and buffers per thread. The same values for any thread count.
  constexpr long long kChunk = 64;
  const int chunks = static_cast<int>((frames + kChunk - 1) / kChunk);
  const int threads =
      std::min(o.threads > 0 ? o.threads : parallel::default_thread_count(), chunks);
  struct Scratch {
    Eigen::FFT<double> fft;
    std::vector<double> frame;
    std::vector<std::complex<double>> spec;
    Eigen::VectorXd power;
  };
  std::vector<Scratch> scratch(static_cast<size_t>(std::max(threads, 1)));
  for (Scratch& sc : scratch) {
    sc.fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
    sc.frame.resize(static_cast<size_t>(nfft));
    sc.power.resize(nfft / 2 + 1);
  }
  parallel::Lease lease(threads);
  lease.workers().run(chunks, [&](int chunk, int thread) {
    Scratch& sc = scratch[static_cast<size_t>(thread)];
    const long long t_end = std::min(frames, (chunk + 1) * kChunk);
    for (long long t = chunk * kChunk; t < t_end; ++t) {
      // Frame t covers samples [t·hop − n_fft/2, t·hop + n_fft/2), zeros outside the signal.
      const long long start = t * hop - half;
      for (long long i = 0; i < nfft; ++i) {
        const long long s = start + i;
        sc.frame[static_cast<size_t>(i)] =
            (s >= 0 && s < n) ? samples[static_cast<size_t>(s)] * window[static_cast<size_t>(i)]
                              : 0.0;
      }
      sc.fft.fwd(sc.spec, sc.frame);
      for (Eigen::Index k = 0; k < sc.power.size(); ++k)
        sc.power[k] = std::norm(sc.spec[static_cast<size_t>(k)]);
      for (int b = 0; b < o.n_mels; ++b) {
        const size_t u = static_cast<size_t>(b);
        const Eigen::Index lo = bands.first[u], len = bands.last[u] - lo;
        mel(t, b) =
            len > 0 ? bands.weights.row(b).segment(lo, len).dot(sc.power.segment(lo, len)) : 0.0;
      }
    }
  });
  return mel;
}

Eigen::MatrixXd mfcc(const std::vector<double>& samples, const MfccOptions& o) {
  Eigen::MatrixXd db = mel_power(samples, o);
  // power_to_db(S, ref=1, amin=1e-10, top_db).
  constexpr double kAmin = 1e-10;
  for (Eigen::Index i = 0; i < db.size(); ++i)
    db.data()[i] = 10.0 * std::log10(std::max(kAmin, db.data()[i]));
  if (o.top_db > 0) {
    const double floor_db = db.maxCoeff() - o.top_db;
    db = db.cwiseMax(floor_db);
  }
  // Orthonormal DCT-II along the mel axis (scipy.fftpack.dct(type=2, norm='ortho')), first n_mfcc.
  const int nm = o.n_mels;
  Eigen::MatrixXd dct(nm, o.n_mfcc);  // #n_mels by #n_mfcc
  for (int k = 0; k < o.n_mfcc; ++k) {
    const double scale = std::sqrt((k == 0 ? 1.0 : 2.0) / nm);
    for (int j = 0; j < nm; ++j)
      dct(j, k) = scale * std::cos(std::numbers::pi * k * (2 * j + 1) / (2.0 * nm));
  }
  Eigen::MatrixXd out = db * dct;
  if (o.standardize) standardize_columns(out);
  return out;
}

void standardize_columns(Eigen::MatrixXd& values) {
  const double rows = static_cast<double>(values.rows());
  if (values.rows() == 0) return;
  for (Eigen::Index c = 0; c < values.cols(); ++c) {
    auto col = values.col(c);
    const double scale = std::max(1.0, col.cwiseAbs().maxCoeff());
    col.array() -= col.mean();
    const double sd = std::sqrt(col.squaredNorm() / rows);
    if (sd > 1e-12 * scale) {
      col /= sd;
    } else {
      col.setZero();
    }
  }
}

}  // namespace mamm::control
