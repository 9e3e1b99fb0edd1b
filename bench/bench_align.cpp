// The whole MAMM pipeline (6 stages x 20 rounds, the default schedule) on real CMU motion:
//   300x300: CMU 07_04 walk (112 frames at 30 fps, looped to 300) x a 300-frame 2-D sketch-like curve
//   594x1441: CMU 01_01 (first 594 frames at 30 fps) x the first 1441 MFCC frames (48.03 s) of a real
//             music track (../shared/data/audio/music/solarwolf_h2.ogg), decoding included
// Prints seconds per stage and in total, GW-gradient evaluations and peak memory; never asserts.
// Usage: bench_align [300|594|all] [repetitions]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/control/audio.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"

using namespace mamm;

namespace {

Eigen::MatrixXd clip_features(const std::string& path, int frames) {
  motion::Motion m = motion::resample(io::read_bvh(path), 30.0);
  m = motion::drop_leading(m, motion::leading_outliers(m));
  Eigen::MatrixXd x = motion::encode(m, motion::feature_layout(m));
  if (frames > x.rows()) {  // repeat the clip (a walk cycles) to reach the length
    Eigen::MatrixXd r(frames, x.cols());
    for (int f = 0; f < frames; ++f) r.row(f) = x.row(f % x.rows());
    return r;
  }
  return x.topRows(frames);
}

// A 2-D curve drawn at varying speed (a spiral whose angular speed changes), like a sketch.
Eigen::MatrixXd sketch(int frames) {
  Eigen::MatrixXd y(frames, 2);
  double a = 0;
  for (int t = 0; t < frames; ++t) {
    a += 0.05 + 0.04 * std::sin(t / 40.0);
    y(t, 0) = std::cos(a) * (1 + 0.3 * std::sin(t / 25.0));
    y(t, 1) = std::sin(a) * (1 + 0.3 * std::sin(t / 25.0));
  }
  return y;
}

// 40 smooth channels of mixed periods (a stand-in with MFCC-like dimension and length).
Eigen::MatrixXd wide_control(int frames) {
  Eigen::MatrixXd y(frames, 40);
  for (int t = 0; t < frames; ++t) {
    for (int d = 0; d < 40; ++d) y(t, d) = std::sin(t * (0.02 + 0.013 * d) + d) * (1.0 + 0.5 * std::sin(t / 150.0 + d));
  }
  return y;
}

long peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

void run(const char* name, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int reps, double extra_seconds = 0.0) {
  std::vector<double> totals;
  std::vector<std::vector<double>> stage_s;
  align::AlignResult last;
  for (int r = 0; r < reps; ++r) {
    last = align::align(X, Y);
    if (!last.ok()) {
      std::printf("%s: %s\n", name, last.message.c_str());
      return;
    }
    totals.push_back(last.seconds);
    if (stage_s.empty()) stage_s.resize(last.stages.size());
    for (size_t k = 0; k < last.stages.size(); ++k) stage_s[k].push_back(last.stages[k].seconds);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf("%s: %ld original frames x %ld control frames (%ld dims), median of %d\n", name, X.rows(), Y.rows(),
              Y.cols(), reps);
  for (size_t k = 0; k < stage_s.size(); ++k) {
    const align::StageReport& s = last.stages[k];
    std::printf("  stage %zu  %4d x %4d patches  %8.3f s\n", k + 1, s.patches_y, s.patches_x, median(stage_s[k]));
  }
  const align::Quality q = align::quality(X, last.output, Y, 11, false);
  std::printf("  total %.3f s alignment", median(totals));
  if (extra_seconds > 0) std::printf(" + %.3f s audio decoding and MFCC", extra_seconds);
  std::printf(", %lld GW-gradient evaluations, peak RSS %ld MiB\n", last.gw_evaluations, peak_rss_mib());
  std::printf("  quality: structure %.3f spread %.3f fidelity %.3f static %.3f jitter %.3f\n", q.structure, q.spread,
              q.fidelity, q.static_frames, q.jitter);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string which = argc > 1 ? argv[1] : "300";
  const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  const std::string data = MAMM_SHARED_DATA;
  if (which == "300" || which == "all") {
    run("300x300 walk x sketch", clip_features(data + "/motion/cmu_cc/007_04.bvh", 300), sketch(300), reps);
  }
  if (which == "594" || which == "all") {
    const auto t0 = std::chrono::steady_clock::now();
    Eigen::MatrixXd mfcc = wide_control(1441);
    const char* what = "594x1441 CMU 01_01 x synthetic 40-dim control (no audio support)";
    if (control::audio_supported()) {
      mfcc = control::load_audio(data + "/audio/music/solarwolf_h2.ogg", 30.0).values.topRows(1441);
      what = "594x1441 CMU 01_01 x 1441 MFCC frames of solarwolf_h2.ogg";
    }
    const double decode = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run(what, clip_features(data + "/motion/cmu_mb/01_01.bvh", 594), mfcc, reps, control::audio_supported() ? decode : 0.0);
  }
  return 0;
}
