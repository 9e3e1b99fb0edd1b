// The library schedule against the dense fast one (docs/libraries.md, "The library schedule"):
// one library (a folder or files, read through the feature cache when given) aligned to a sine
// by each schedule through pipeline::run_alignment, as `mamm align` runs it; prints per schedule
// the wall time (selection and dense step), frames aligned to, §7 figures (structure, fidelity,
// the output's dominant period against the sine's) and the clean-motion figures. Figures only,
// no pass or fail.
//   bench_library LIBRARY [--cache FILE] [--seconds S] [--period FRAMES] [--schedules fast,library]
//                 [--budget N]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "mamm/align/metrics.hpp"
#include "mamm/pipeline/library_cache.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_alignment.hpp"

using namespace mamm;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: bench_library LIBRARY [--cache FILE] [--seconds S] [--period FRAMES] "
                 "[--schedules fast,library] [--budget N]\n");
    return 2;
  }
  std::string cache, schedules = "fast,library";
  double seconds = 60.0, period = 60.0;
  int budget = 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--cache") cache = v;
    if (a == "--seconds") seconds = std::atof(v.c_str());
    if (a == "--period") period = std::atof(v.c_str());
    if (a == "--schedules") schedules = v;
    if (a == "--budget") budget = std::atoi(v.c_str());
  }
  pipeline::RunOptions base;
  if (budget > 0) base.align.library_budget = budget;
  const auto t0 = std::chrono::steady_clock::now();
  const pipeline::LibraryRead read =
      pipeline::read_library(pipeline::expand_motion_paths({argv[1]}), base, cache);
  const double read_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const pipeline::PreparedOriginal& lib = read.original;
  control::Sequence s;
  s.kind = "wave";
  s.fps = base.fps;
  const int frames = static_cast<int>(std::lround(seconds * base.fps)) + 1;
  s.values.resize(frames, 1);
  for (int f = 0; f < frames; ++f) s.values(f, 0) = std::sin(2.0 * M_PI * f / period);
  const pipeline::PreparedControl y = pipeline::prepare_control(s, base, "sine");
  std::printf(
      "library %s: %d frames in %zu clips, read in %.1f s%s; control: sine of period %.0f "
      "frames, %d frames\n",
      argv[1], lib.frames(), lib.clips.size(), read_s, read.from_cache ? " (cache)" : "", period,
      y.frames());
  // skate: the output's foot skate against the original it was aligned to (the library schedule's
  // is its selection, the sub-library); out and orig: the output's and that original's own foot
  // skate (skeleton heights per second), so the outputs of the two schedules compare directly.
  std::printf("%-8s %8s %8s %8s %9s %8s %7s %5s %5s %7s %7s %7s %7s\n", "schedule", "frames",
              "select_s", "align_s", "structure", "fidelity", "period", "pops", "flips", "height",
              "skate", "out", "orig");
  std::stringstream list(schedules);
  for (std::string name; std::getline(list, name, ',');) {
    pipeline::RunOptions o = base;
    o.align.schedule = *align::parse_schedule(name);
    const pipeline::Outcome out = pipeline::run_alignment(lib, y, o);
    if (!out.ok()) {
      std::printf("%-8s failed: %s\n", name.c_str(), out.result.message.c_str());
      continue;
    }
    const motion::PhysicalQuality& ph = out.physical;
    std::printf("%-8s %8d %8.1f %8.1f %9.3f %8.3f %7.1f %5d %5d %7.3f %6.2fx %7.4f %7.4f\n",
                name.c_str(), out.library.used ? out.library.frames : lib.frames(),
                out.library.seconds, out.result.seconds, out.quality.structure,
                out.quality.fidelity, align::dominant_period(out.result.output), ph.pops, ph.flips,
                std::max(ph.root_height_outside, ph.lowest_height_outside), ph.foot_skate_ratio,
                ph.foot_skate, ph.original_foot_skate);
  }
  return 0;
}
