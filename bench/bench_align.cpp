// The whole MAMM pipeline (6 stages x 20 rounds, the default schedule) on real CMU motion:
//   300x300: CMU 07_04 walk (112 frames at 30 fps, looped to 300) x a 300-frame 2-D sketch-like
//   curve 594x1441: CMU 01_01 (first 594 frames at 30 fps) x the first 1441 MFCC frames (48.03 s)
//   of a real
//             music track (../shared/data/audio/music/solarwolf_h2.ogg), decoding included
//   1200x1200: CMU 01_01 (688 frames at 30 fps, played forwards then backwards to 1200) x a
//              1200-frame sketch-like curve
// Prints median seconds per stage and in total, GW-gradient evaluations and their FLOPs, GFLOP/s,
// peak memory, the quality figures, and this run's GEMM rate (to compare machines as ratios);
// never asserts.
// Usage: bench_align [300|594|1200|all] [repetitions] [--threads N] [--exact]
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

int g_threads = 0;  // the library default: one per core
align::Schedule g_schedule = align::Schedule::Fast;

// The clip's features at 30 fps, cut to `frames`, or extended to it by repeating the clip
// (ping_pong: forwards, backwards, forwards... so that no seam jumps).
Eigen::MatrixXd clip_features(const std::string& path, int frames, bool ping_pong = false) {
  motion::Motion m = motion::resample(io::read_bvh(path), 30.0);
  m = motion::drop_leading(m, motion::leading_outliers(m));
  Eigen::MatrixXd x = motion::encode(m, motion::feature_layout(m));
  if (frames > x.rows()) {  // repeat the clip (a walk cycles) to reach the length
    Eigen::MatrixXd r(frames, x.cols());
    const int n = static_cast<int>(x.rows());
    for (int f = 0; f < frames; ++f) {
      const int c = f % (2 * n - 2);
      r.row(f) = x.row(ping_pong ? (c < n ? c : 2 * n - 2 - c) : f % n);
    }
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
    for (int d = 0; d < 40; ++d)
      y(t, d) = std::sin(t * (0.02 + 0.013 * d) + d) * (1.0 + 0.5 * std::sin(t / 150.0 + d));
  }
  return y;
}

long peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// This machine's Eigen GEMM rate in this run (single thread, as the solver's GEMMs run on each
// thread): a 1024 x 1024 by 1024 x 1024 product, median of 5.
template <typename M>
double gemm_gflops() {
  const M A = M::Random(1024, 1024), B = M::Random(1024, 1024);
  M C(1024, 1024);
  std::vector<double> t;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    C.noalias() = A * B;
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  volatile double sink = static_cast<double>(C(1, 2));
  (void)sink;
  return 2.0 * 1024 * 1024 * 1024 / median(t) / 1e9;
}

// FLOPs of one GW gradient at ly x lx plan entries: the exact schedule's two GEMMs D_Y T D_X, or
// the fast schedule's factored pass (ot/solve_factored.cpp): z = A W_X and T U_X (2 r_X each per
// entry), the column sums (2 per entry), then the small W_Y (T U_X) and U_Y (...) products.
double gw_flops(const align::AlignOptions& o, double ly, double lx) {
  if (o.schedule == align::Schedule::Exact) return 2 * ly * ly * lx + 2 * ly * lx * lx;
  const double ry = o.rank_y, rx = o.rank_x;
  return 4 * rx * ly * lx + 2 * ly * lx + 4 * ly * ry * rx;
}

void run(const char* name, const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int reps,
         double extra_seconds = 0.0) {
  std::vector<double> totals;
  std::vector<std::vector<double>> stage_s;
  align::AlignResult last;
  align::AlignOptions o;
  o.threads = g_threads;
  o.schedule = g_schedule;
  for (int r = 0; r < reps; ++r) {
    last = align::align(X, Y, o);
    if (!last.ok()) {
      std::printf("%s: %s\n", name, last.message.c_str());
      return;
    }
    totals.push_back(last.seconds);
    if (stage_s.empty()) stage_s.resize(last.stages.size());
    for (size_t k = 0; k < last.stages.size(); ++k) stage_s[k].push_back(last.stages[k].seconds);
  }
  std::printf(
      "%s: %ld original frames x %ld control frames (%ld dims), %s schedule, %d thread(s), median "
      "of %d\n",
      name, X.rows(), Y.rows(), Y.cols(), align::to_string(o.schedule), o.thread_count(), reps);
  double flops = 0;
  for (size_t k = 0; k < stage_s.size(); ++k) {
    const align::StageReport& s = last.stages[k];
    const double f = static_cast<double>(s.gw_evaluations) * gw_flops(o, s.patches_y, s.patches_x);
    flops += f;
    std::printf(
        "  stage %zu  %4d x %4d patches  %8.3f s  %5lld GW gradients  %6.2f GFLOP in them\n", k + 1,
        s.patches_y, s.patches_x, median(stage_s[k]), s.gw_evaluations, f / 1e9);
  }
  const double total = median(totals);
  const align::Quality q = align::quality(X, last.output, Y, 11, false);
  std::printf("  total %.3f s alignment", total);
  if (extra_seconds > 0)
    std::printf(" + %.3f s audio decoding and MFCC = %.3f s", extra_seconds, total + extra_seconds);
  std::printf(
      ", %lld GW-gradient evaluations, %.2f GFLOP in them (%.2f GFLOP/s of the total time), peak "
      "RSS %ld MiB\n",
      last.gw_evaluations, flops / 1e9, flops / 1e9 / total, peak_rss_mib());
  std::printf("  quality: structure %.3f spread %.3f fidelity %.3f static %.3f jitter %.3f\n",
              q.structure, q.spread, q.fidelity, q.static_frames, q.jitter);
}

}  // namespace

int main(int argc, char** argv) {
  std::string which = "300";
  int reps = 3;
  std::vector<std::string> pos;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) {
      g_threads = std::max(0, std::atoi(argv[++i]));
    } else if (a == "--exact") {
      g_schedule = align::Schedule::Exact;
    } else if (a == "-h" || a == "--help") {
      std::printf("usage: bench_align [300|594|1200|all] [repetitions] [--threads N] [--exact]\n");
      return 0;
    } else {
      pos.push_back(a);
    }
  }
  if (!pos.empty()) which = pos[0];
  if (pos.size() > 1) reps = std::max(1, std::atoi(pos[1].c_str()));
  const std::string data = MAMM_SHARED_DATA;
  std::printf(
      "bench_align: Eigen GEMM rate in this run %.1f GFLOP/s float, %.1f double (1 thread, "
      "1024^3)\n",
      gemm_gflops<Eigen::MatrixXf>(), gemm_gflops<Eigen::MatrixXd>());
  if (which == "300" || which == "all") {
    run("300x300 walk x sketch", clip_features(data + "/motion/cmu_cc/007_04.bvh", 300),
        sketch(300), reps);
  }
  if (which == "594" || which == "all") {
    Eigen::MatrixXd mfcc = wide_control(1441);
    const char* what = "594x1441 CMU 01_01 x synthetic 40-dim control (no audio support)";
    double decode = 0.0;
    if (control::audio_supported()) {
      // The paper's case: 48 s of music, 1441 MFCC frames; only those 48 s are decoded
      // (--control-range 0:48). Median over the repetitions, like the alignment.
      std::vector<double> t;
      for (int r = 0; r < std::max(reps, 1); ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        mfcc = control::load_audio(data + "/audio/music/solarwolf_h2.ogg", 30.0, false, 0.0, 48.0)
                   .values;
        t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      decode = median(t);
      what = "594x1441 CMU 01_01 x 1441 MFCC frames of the first 48 s of solarwolf_h2.ogg";
    }
    if (mfcc.rows() != 1441)
      std::printf("note: %lld MFCC frames, not 1441\n", static_cast<long long>(mfcc.rows()));
    run(what, clip_features(data + "/motion/cmu_mb/01_01.bvh", 594), mfcc, reps, decode);
  }
  if (which == "1200" || which == "all") {
    run("1200x1200 CMU 01_01 (688 frames, ping-pong) x sketch",
        clip_features(data + "/motion/cmu_mb/01_01.bvh", 1200, true), sketch(1200), reps);
  }
  return 0;
}
