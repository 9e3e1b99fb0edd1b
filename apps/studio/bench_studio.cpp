// bench_studio: re-alignment latency of a 300-frame sketch in the studio's core, the path one edit
// takes (parse the request, align, decode, BVH and JSON). Prints medians; never fails on time.
//
//   bench_studio [--motion M.bvh] [--reps N] [--full-reps N] [--warm-only]
//
// --warm-only stops after the warm re-alignments (to profile them).
//
// Figures: the first full alignment (default schedule); then for an edited sketch (20 points
// moved) the warm-started re-alignment the studio runs after an edit (align::realign from the
// previous result's plan, each edit continuing from the one before), the live preview
// (preview_options(), what a cold request with refine shows first) and a cold full alignment of
// the edited sketch.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "mamm/io/atomic_file.hpp"
#include "studio_core.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// A 10-second figure-eight drawn at 30 points per second: 300 frames at the working rate.
json sketch(double bump) {
  json pts = json::array();
  for (int i = 0; i < 300; ++i) {
    const double t = i / 30.0;
    const double a = 2 * M_PI * t / 5.0;
    double x = 400 + 200 * std::sin(a), y = 300 + 120 * std::sin(2 * a);
    if (i >= 140 && i < 160) y += bump * std::sin(M_PI * (i - 140) / 20.0);  // the edit
    pts.push_back({x, y, t});
  }
  return pts;
}

}  // namespace

int main(int argc, char** argv) {
  std::string motion = std::string(MAMM_STUDIO_DATA_DIR) + "/cmu_01_01_30fps.bvh";
  int reps = 7, full_reps = 1;
  bool warm_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--motion" && i + 1 < argc) {
      motion = argv[++i];
    } else if (a == "--reps" && i + 1 < argc) {
      reps = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--warm-only") {
      warm_only = true;
    } else if (a == "--full-reps" && i + 1 < argc) {
      full_reps = std::max(0, std::atoi(argv[++i]));
    } else {
      std::fprintf(
          stderr,
          "usage: bench_studio [--motion M.bvh] [--reps N] [--full-reps N] [--warm-only]\n");
      return 2;
    }
  }
  try {
    const auto original = mamm::studio::make_original(mamm::io::read_file(motion), motion);
    auto request = [&](double bump) {
      json body = {{"control", {{"type", "sketch"}, {"points", sketch(bump)}}},
                   {"options", {{"refine", true}}}};
      return mamm::studio::parse_align_request(body, *original);
    };
    const auto first = request(0.0);
    std::printf(
        "bench_studio: original %d frames, sketch %d frames at %.0f fps; full schedule %d stages x "
        "%d rounds, "
        "preview %d stages x %d rounds (%d iterations) on 3x shorter sequences\n",
        original->prepared.frames(), first.control.frames(), mamm::studio::kFps,
        first.options.align.stages, first.options.align.rounds, first.preview.stages,
        first.preview.rounds, first.preview.solver_iterations);
    std::fflush(stdout);
    mamm::studio::AlignOutput out, first_out;
    std::vector<double> full;
    for (int r = 0; r < std::max(full_reps, 1); ++r) {
      const auto t0 = Clock::now();
      mamm::studio::run_alignment(*original, first, true, {}, first_out);
      full.push_back(ms_since(t0));
    }
    std::printf("first alignment (full schedule): median %.0f ms over %d run(s)\n", median(full),
                std::max(full_reps, 1));
    std::vector<double> warm, warm_align;
    mamm::align::WarmStart ws;
    ws.plan = first_out.plan;
    ws.control = first_out.control;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = Clock::now();
      const auto edited = request(10.0 + r);
      mamm::studio::run_alignment(*original, edited, true, {}, out, &ws);
      warm.push_back(ms_since(t0));
      warm_align.push_back(1e3 * out.seconds);
      if (!out.warm_started) {
        std::fprintf(stderr, "bench_studio: the re-alignment did not start warm\n");
        return 1;
      }
      ws.plan = out.plan;
      ws.control = out.control;
    }
    std::printf(
        "re-alignment after an edit, warm start (parse + realign + decode + encode): median %.1f "
        "ms "
        "over %d runs (realign %.1f ms)\n",
        median(warm), reps, median(warm_align));
    if (warm_only) return 0;
    std::vector<double> preview, parse, align_only;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = Clock::now();
      const auto edited = request(10.0 + r);  // a small change: 20 points moved
      parse.push_back(ms_since(t0));
      mamm::studio::run_alignment(*original, edited, false, {}, out);
      preview.push_back(ms_since(t0));
      align_only.push_back(1e3 * out.seconds);
    }
    std::printf(
        "re-alignment after an edit, live preview (parse + align + decode + encode): median %.1f "
        "ms over %d runs "
        "(parse %.1f ms, align %.1f ms)\n",
        median(preview), reps, median(parse), median(align_only));
    std::vector<double> refine;
    for (int r = 0; r < full_reps; ++r) {
      const auto edited = request(15.0 + r);
      const auto t0 = Clock::now();
      mamm::studio::run_alignment(*original, edited, true, {}, out);
      refine.push_back(ms_since(t0));
    }
    if (full_reps > 0)
      std::printf("re-alignment after an edit, cold full schedule: median %.0f ms over %d run(s)\n",
                  median(refine), full_reps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_studio: %s\n", e.what());
    return 1;
  }
  return 0;
}
