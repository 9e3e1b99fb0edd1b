// align::Stream against the Targets of issue 20 (docs/streaming.md): a 600-frame original (the
// bundled CMU 01_01, first 600 frames at 30 fps) and three controls arriving at 30 fps in real
// time: a wave (a sine whose period changes), a sketch (2-D curve), the sketch with 9 soft keys
// and a hard key, and 40-dim MFCC (of data/loop_compus.flac when audio is built, else of a
// synthetic tone; tiled to length).
//
// Latency of output frame f: the wall time from the arrival of control frame f to the moment
// frame f is returned by pull(), on a simulated real-time clock: control frame n arrives at n / fps
// s, each push starts when both it has arrived and the previous push has finished (so a step
// slower than real time delays the ones after it). It is the lookahead (waiting for later control)
// plus the compute time of the push that makes the frame final. Printed: median, 95th and 99th
// percentiles and max, next to the target lookahead + 50 ms, and the step times (pushes that ran
// a step; the cold solve is the align() at patch + 1 frames, which releases nothing; the first
// release the warm step that releases the first frames). Then the real-time factor: the stream's
// duration over its compute time, for `minutes` of each control (default 2; 60 = the Targets'
// hour). Never asserts. Usage: bench_stream [minutes] [--threads N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "mamm/align/stream.hpp"
#include "mamm/control/audio.hpp"
#include "mamm/control/mfcc.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"

using namespace mamm;
using Clock = std::chrono::steady_clock;

namespace {

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double last = static_cast<double>(v.size() - 1);
  return v[static_cast<size_t>(std::min(last, std::floor(p * last)))];
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// Streams Y frame by frame on the simulated clock; returns the compute seconds.
double run(const char* name, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, double fps,
           const align::AlignOptions& opt, bool report_latency, const align::Constraints& c = {}) {
  align::Stream s(X, opt, {}, c);
  if (!s.ok()) {
    std::printf("%s: %s\n", name, s.message().c_str());
    return 0;
  }
  std::vector<double> latency_ms, step_ms;
  double clock = 0.0, compute = 0.0;
  int pulled = 0;
  double cold_ms = 0.0, first_release_ms = -1.0;
  for (Eigen::Index n = 0; n < Y.rows(); ++n) {
    const double arrival = static_cast<double>(n) / fps;
    clock = std::max(clock, arrival);
    const int steps_before = s.steps();
    const auto t0 = Clock::now();
    s.push(Y.row(n));
    const Eigen::MatrixXd out = s.pull();
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    compute += dt;
    clock += dt;
    if (s.steps() > steps_before) step_ms.push_back(1e3 * dt);
    if (steps_before == 0 && s.steps() > 0) cold_ms = 1e3 * dt;
    if (out.rows() > 0 && first_release_ms < 0.0) first_release_ms = 1e3 * dt;
    for (Eigen::Index i = 0; i < out.rows(); ++i, ++pulled)
      latency_ms.push_back(1e3 * (clock - static_cast<double>(pulled) / fps));
  }
  if (!s.ok()) {
    std::printf("%s: %s\n", name, s.message().c_str());
    return 0;
  }
  const auto t0 = Clock::now();
  s.finish();
  compute += std::chrono::duration<double>(Clock::now() - t0).count();
  const double seconds = static_cast<double>(Y.rows()) / fps;
  if (report_latency) {
    std::printf(
        "%-7s %5lld frames x %2lld dims: latency median %6.1f ms, p95 %6.1f, p99 %6.1f, max "
        "%6.1f (target <= %.0f ms); step median %5.1f ms, max %5.1f, cold solve %5.1f, first "
        "release %5.1f; real-time factor %.1f\n",
        name, static_cast<long long>(Y.rows()), static_cast<long long>(Y.cols()),
        pct(latency_ms, 0.5), pct(latency_ms, 0.95), pct(latency_ms, 0.99), pct(latency_ms, 1.0),
        1e3 * align::StreamOptions{}.lookahead / fps + 50.0, pct(step_ms, 0.5), pct(step_ms, 1.0),
        cold_ms, first_release_ms, seconds / compute);
  } else {
    std::printf("%-7s %.0f min (%lld frames): compute %.1f s, real-time factor %.1f\n", name,
                seconds / 60.0, static_cast<long long>(Y.rows()), compute, seconds / compute);
  }
  return compute;
}

Eigen::MatrixXd tiled(const Eigen::MatrixXd& y, Eigen::Index frames) {
  Eigen::MatrixXd out(frames, y.cols());
  for (Eigen::Index i = 0; i < frames; ++i) out.row(i) = y.row(i % y.rows());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  double minutes = 2.0;
  align::AlignOptions opt;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
      opt.threads = std::atoi(argv[++i]);
    } else {
      minutes = std::atof(argv[i]);
    }
  }
  const double fps = 30.0;
  motion::Motion m =
      motion::resample(io::read_bvh(std::string(MAMM_REPO_DATA) + "/cmu_01_01_30fps.bvh"), fps);
  m = motion::drop_leading(m, motion::leading_outliers(m));
  const Eigen::MatrixXd X = motion::encode(m, motion::feature_layout(m)).topRows(600);
  std::printf("bench_stream: original %lld frames x %lld features at 30 fps; load %s; threads %d\n",
              static_cast<long long>(X.rows()), static_cast<long long>(X.cols()),
              load_average().c_str(), opt.thread_count());

  const Eigen::Index frames = 1800;  // latency runs: 60 s of each control
  Eigen::MatrixXd wave(frames, 1), sketch(frames, 2);
  for (Eigen::Index t = 0; t < frames; ++t) {
    const double s = static_cast<double>(t) / fps;
    const double period = s < 20 ? 1.5 : s < 40 ? 0.8 : 2.0;  // seconds
    wave(t, 0) = std::sin(2 * M_PI * s / period);
    sketch(t, 0) = 200 * std::cos(2 * M_PI * s / 3.0);
    sketch(t, 1) = 120 * std::sin(4 * M_PI * s / 3.0) + 10 * std::sin(2 * M_PI * s / 0.7);
  }
  Eigen::MatrixXd mfcc;
  const char* mfcc_from = "a synthetic tone";
  if (control::audio_supported()) {
    mfcc = control::load_audio(std::string(MAMM_REPO_DATA) + "/loop_compus.flac", fps).values;
    mfcc_from = "data/loop_compus.flac";
  } else {
    control::MfccOptions mo;
    mo.fps = fps;
    std::vector<double> tone(static_cast<size_t>(mo.sample_rate * 10));
    for (size_t i = 0; i < tone.size(); ++i)
      tone[i] = std::sin(2 * M_PI * 440 * static_cast<double>(i) / mo.sample_rate) *
                static_cast<double>(1 + (i / 11025) % 3);
    mfcc = control::mfcc(tone, mo);
  }
  std::printf("MFCC of %s: %lld frames, tiled\n", mfcc_from, static_cast<long long>(mfcc.rows()));

  run("wave", X, wave, fps, opt, true);
  run("sketch", X, sketch, fps, opt, true);
  // The sketch with keys: 8 soft keys by control frame joining the solves every 7.5 s (each a
  // new factorisation of D_X with the examples, in the step it arrives), one by a value, and a
  // hard key.
  align::Constraints keys;
  for (int k = 0; k < 8; ++k)
    keys.soft.push_back({100 + 225 * k, Eigen::VectorXd(), 50 + 60 * k, 1.0});
  keys.soft.push_back({-1, Eigen::Vector2d(200.0, 0.0), 300, 1.0});
  keys.hard.push_back({900, 250});
  run("keyed", X, sketch, fps, opt, true, keys);
  run("mfcc40", X, tiled(mfcc, frames), fps, opt, true);

  const auto long_frames = static_cast<Eigen::Index>(minutes * 60 * fps);
  run("mfcc40", X, tiled(mfcc, long_frames), fps, opt, false);
  std::printf("load after: %s\n", load_average().c_str());
  return 0;
}
