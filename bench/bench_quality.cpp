// Quality figures of ALGORITHM.md §7 on real CMU clips, for --schedule exact (double) and fast (in
// double, and in the default single precision) side by side:
// sine periods followed by a walk, label purity, a known time-warp tracked, plus structure,
// fidelity, static and jitter, and the seconds each took. Prints; never asserts.
// Usage: bench_quality [--fast-only] [--iterations K] [--rounds M] (to measure a schedule change
// against the reference: K mirror-descent iterations per solve, M rounds per stage)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"

using namespace mamm;

namespace {
const std::string kData = std::string(MAMM_SHARED_DATA) + "/motion/";

Eigen::MatrixXd clip(const std::string& rel, int max_frames = 0, int* dropped = nullptr) {
  motion::Motion m = motion::resample(io::read_bvh(kData + rel), 30.0);
  const int d = motion::leading_outliers(m);
  if (dropped) *dropped = d;
  m = motion::drop_leading(m, d);
  Eigen::MatrixXd x = motion::encode(m, motion::feature_layout(m));
  return max_frames > 0 && x.rows() > max_frames ? Eigen::MatrixXd(x.topRows(max_frames)) : x;
}

Eigen::MatrixXd sine(int n, double period) {
  Eigen::MatrixXd y(n, 1);
  for (int t = 0; t < n; ++t) y(t, 0) = std::sin(2 * M_PI * t / period);
  return y;
}

void line(const char* what, const align::AlignOptions& o, const Eigen::MatrixXd& X,
          const Eigen::MatrixXd& Y, const align::AlignResult& r, const std::string& extra) {
  const align::Quality q = align::quality(X, r.output, Y, 11, false);
  const std::string s =
      std::string(align::to_string(o.schedule)) + (o.single_precision() ? "/single" : "/double");
  std::printf(
      "%-28s %-12s %6.2f s  structure %.3f  spread %.3f  fidelity %.3f  static %+.3f  jitter %.3f  "
      "%s\n",
      what, s.c_str(), r.seconds, q.structure, q.spread, q.fidelity, q.static_frames, q.jitter,
      extra.c_str());
}
}  // namespace

int main(int argc, char** argv) {
  bool fast_only = false;
  align::AlignOptions base;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--fast-only") {
      fast_only = true;
    } else if (a == "--iterations" && i + 1 < argc) {
      base.solver_iterations = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--rounds" && i + 1 < argc) {
      base.rounds = std::max(1, std::atoi(argv[++i]));
    } else {
      std::printf("usage: bench_quality [--fast-only] [--iterations K] [--rounds M]\n");
      return a == "-h" || a == "--help" ? 0 : 2;
    }
  }
  // The reference (exact, double), the fast schedule in double, and the default (fast, single).
  const std::pair<align::Schedule, align::Precision> runs[] = {
      {align::Schedule::Exact, align::Precision::Auto},
      {align::Schedule::Fast, align::Precision::Double},
      {align::Schedule::Fast, align::Precision::Auto}};
  for (const auto& [s, p] : runs) {
    if (fast_only && !(s == align::Schedule::Fast && p == align::Precision::Auto)) continue;
    align::AlignOptions o = base;
    o.schedule = s;
    o.precision = p;
    const Eigen::MatrixXd walk = clip("cmu_cc/007_04.bvh");
    for (double period : {80.0, 22.0}) {
      const Eigen::MatrixXd Y = sine(300, period);
      const align::AlignResult r = align::align(walk, Y, o);
      char extra[64];
      std::snprintf(extra, sizeof(extra), "period %.1f (control %.0f)",
                    align::dominant_period(r.output), period);
      line(period > 50 ? "walk x slow sine" : "walk x fast sine", o, walk, Y, r, extra);
    }
    // Labels A B A over a walk joined to punches.
    const Eigen::MatrixXd punch = clip("cmu_cc/002_05.bvh", 150);
    Eigen::MatrixXd X(walk.rows() + punch.rows(), walk.cols());
    X << walk, punch;
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(300, 2);
    L.block(0, 0, 100, 1).setOnes();
    L.block(100, 1, 100, 1).setOnes();
    L.block(200, 0, 100, 1).setOnes();
    const align::AlignResult rl = align::align(X, L, o);
    const Eigen::VectorXi nl = align::nearest_rows(rl.output, X);
    double pure = 0;
    for (int label = 0; label < 2; ++label) {
      int walkish = 0, total = 0;
      for (int t = 0; t < 300; ++t) {
        if (L(t, label) == 1.0) {
          ++total;
          walkish += nl[t] < walk.rows();
        }
      }
      pure += std::max(walkish, total - walkish);
    }
    line("labels A-B-A (walk|punch)", o, X, L, rl,
         "purity " + std::to_string(pure / 300.0).substr(0, 5));
    // Motion to motion through a known warp (as tests/align).
    int dropped = 0;
    const Eigen::MatrixXd mb = clip("cmu_mb/01_01.bvh", 240, &dropped);
    const motion::Motion cc = motion::resample(io::read_bvh(kData + "cmu_cc/001_01.bvh"), 30.0);
    const Eigen::MatrixXd ccf = motion::encode(cc, motion::feature_layout(cc));
    const int n = 240;
    Eigen::VectorXd w(n);
    Eigen::MatrixXd Y(n, ccf.cols());
    for (int t = 0; t < n; ++t) {
      const double u = t / static_cast<double>(n - 1);
      w[t] = (n - 12) * (u + 0.15 * std::sin(2 * M_PI * u) / M_PI);
      const double src = std::clamp(w[t] + dropped, 0.0, static_cast<double>(ccf.rows() - 1));
      const int f0 = static_cast<int>(src), f1 = std::min(f0 + 1, static_cast<int>(ccf.rows()) - 1);
      Y.row(t) = (1 - (src - f0)) * ccf.row(f0) + (src - f0) * ccf.row(f1);
    }
    const align::AlignResult rw = align::align(mb, Y, o);
    const Eigen::VectorXi nw = align::nearest_rows(rw.output, mb);
    std::vector<double> err(n);
    for (int t = 0; t < n; ++t) err[t] = std::abs(nw[t] - w[t]);
    std::nth_element(err.begin(), err.begin() + n / 2, err.end());
    line("01_01 (31 j.) x warped 100 j.", o, mb, Y, rw,
         "median warp error " + std::to_string(err[n / 2]).substr(0, 4) + " frames");
  }
  return 0;
}
