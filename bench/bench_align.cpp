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
// For 300 and 594 it then runs the same case as a user does, the whole `mamm align` command from
// process start to exit (reading the files, audio decoding, alignment, foot lock, report, BVH
// written), and prints its median wall time next to the in-process figure, with the alignment
// seconds the command itself reported, so the two cannot drift apart unseen.
// Usage: bench_align [300|594|1200|all] [repetitions] [--threads N] [--exact] [--no-command]
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/control/audio.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"

using namespace mamm;

namespace {

int g_threads = 0;  // the library default: one per core
align::Schedule g_schedule = align::Schedule::Fast;
#ifndef MAMM_CLI
#define MAMM_CLI ""  // built without the CLI: no whole-command line
#endif
bool g_command = MAMM_CLI[0] != '\0';  // also time the whole `mamm align` command
bool g_keep = false;  // --keep: leave the command's input files and print its command line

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

// A file name in the temporary folder for this run: STEM, this process's id, EXT.
std::string temp_file(const std::string& stem, const char* ext) {
  return (std::filesystem::temp_directory_path() / (stem + std::to_string(::getpid()) + ext))
      .string();
}

// The clip at 30 fps as bench's clip_features cuts or repeats it, as a BVH file for the command.
std::string clip_file(const std::string& path, int frames, const std::string& name) {
  motion::Motion m = motion::resample(io::read_bvh(path), 30.0);
  m = motion::drop_leading(m, motion::leading_outliers(m));
  motion::Motion r = m;
  r.resize(frames);
  for (int f = 0; f < frames; ++f) {
    const int src = f % m.frames();
    r.translations.row(f) = m.translations.row(src);
    for (int j = 0; j < m.joints(); ++j) r.rotation(f, j) = m.rotation(src, j);
  }
  const std::string out = temp_file(name, ".bvh");
  io::write_bvh(out, r);
  return out;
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

// The whole command, as a user times it: `mamm align ARGS` from fork to exit (its output thrown
// away), median wall seconds of `reps` runs after one warm-up run (the files in the page cache, as
// on a user's second try), and the median of the alignment seconds it reports (--report).
void run_command(const char* name, std::vector<std::string> args, int reps) {
  const std::string report = temp_file("bench_align_report_", ".json");
  const std::string out = temp_file("bench_align_out_", ".bvh");
  args.insert(args.begin(), {MAMM_CLI, "align"});
  args.insert(args.end(),
              {"--out", out, "--report", report, "--threads", std::to_string(g_threads)});
  if (g_schedule == align::Schedule::Exact) args.insert(args.end(), {"--schedule", "exact"});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  if (g_keep) {
    std::printf("  command:");
    for (const std::string& a : args) std::printf(" %s", a.c_str());
    std::printf("\n");
  }
  std::vector<double> wall, aligned;
  std::vector<std::vector<double>> stage_s;
  for (int r = 0; r <= reps; ++r) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    const auto t0 = std::chrono::steady_clock::now();
    pid_t pid = 0;
    const int e = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    int status = 0;
    if (e != 0 || ::waitpid(pid, &status, 0) != pid || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0) {
      std::printf("  whole command: %s failed (%s)\n", MAMM_CLI,
                  e != 0 ? std::strerror(e) : "non-zero exit; run it by hand to see why");
      return;
    }
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r == 0) continue;  // the warm-up
    wall.push_back(t);
    std::ifstream f(report);
    const nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
    if (!j.is_object() || !j.contains("seconds") || !j.contains("stages")) continue;
    aligned.push_back(j["seconds"].get<double>());
    stage_s.resize(j["stages"].size());
    for (size_t k = 0; k < stage_s.size(); ++k)
      stage_s[k].push_back(j["stages"][k]["seconds"].get<double>());
  }
  std::filesystem::remove(report);
  std::filesystem::remove(out);
  std::printf(
      "  whole command (%s): %.3f s wall, of which %.3f s of alignment as it reports; stages", name,
      median(wall), median(aligned));
  for (const std::vector<double>& st : stage_s) std::printf(" %.3f", median(st));
  std::printf(" s; median of %d\n", reps);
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
    } else if (a == "--no-command") {
      g_command = false;
    } else if (a == "--keep") {
      g_keep = true;
    } else if (a == "-h" || a == "--help") {
      std::printf(
          "usage: bench_align [300|594|1200|all] [repetitions] [--threads N] [--exact] "
          "[--no-command] [--keep]\n"
          "  --keep: leave the whole command's input files in the temporary folder and print its\n"
          "  command line (to profile or time it by hand)\n");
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
    const Eigen::MatrixXd curve = sketch(300);
    run("300x300 walk x sketch", clip_features(data + "/motion/cmu_cc/007_04.bvh", 300), curve,
        reps);
    if (g_command) {
      // The same walk repeated to 300 frames as a BVH file, and the curve as a sketch file with
      // a time per point (30 per second), as the studio and the README's examples write them.
      const std::string walk = clip_file(data + "/motion/cmu_cc/007_04.bvh", 300, "bench_walk_");
      const std::string pen = temp_file("bench_sketch_", ".json");
      nlohmann::json points = nlohmann::json::array();
      for (int t = 0; t < curve.rows(); ++t) points.push_back({curve(t, 0), curve(t, 1), t / 30.0});
      std::ofstream(pen) << nlohmann::json{{"points", points}}.dump();
      run_command("a BVH of the walk repeated to 300 frames, the curve as a sketch file",
                  {"--motion", walk, "--trim", "none", "--control", pen}, reps);
      if (!g_keep) {
        std::filesystem::remove(walk);
        std::filesystem::remove(pen);
      }
    }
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
    if (g_command && control::audio_supported()) {
      run_command("01_01.bvh --range 0:19.8, the .ogg with --control-range 0:48",
                  {"--motion", data + "/motion/cmu_mb/01_01.bvh", "--range", "0:19.8", "--control",
                   data + "/audio/music/solarwolf_h2.ogg", "--control-range", "0:48"},
                  reps);
    }
  }
  if (which == "1200" || which == "all") {
    run("1200x1200 CMU 01_01 (688 frames, ping-pong) x sketch",
        clip_features(data + "/motion/cmu_mb/01_01.bvh", 1200, true), sketch(1200), reps);
  }
  return 0;
}
