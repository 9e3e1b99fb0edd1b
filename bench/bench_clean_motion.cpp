// Clean-motion figures (ALGORITHM.md §7: pops, flips, height, foot skate) of every motion clip of
// ../shared/data/motion aligned with default options to each control of clean_motion_cases.hpp,
// with and without --loop. Prints one row per alignment (and the contact shares: floor, o_flr) and
// the worst case; never fails on time.
//
//   bench_clean_motion [--quick] [--foot-lock off] [--carry-root off] [--swing off]
//                      [clip-substring ...]
//     --quick: 2 stages of 6 rounds instead of the default schedule
//     --carry-root off: the foot lock with the root as blended (what it did before RootCarrier)
//     --swing off: the foot lock without the swing clearance (what it did before it had one)
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "clean_motion_cases.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_alignment.hpp"

using namespace mamm;

int main(int argc, char** argv) {
  pipeline::RunOptions base;
  std::vector<std::string> filters;
  bool swing = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      base.align.stages = 2;
      base.align.rounds = 6;
    } else if (std::strcmp(argv[i], "--foot-lock") == 0 && i + 1 < argc) {
      base.foot_lock = std::strcmp(argv[++i], "off") != 0;
    } else if (std::strcmp(argv[i], "--carry-root") == 0 && i + 1 < argc) {
      base.carry_root = std::strcmp(argv[++i], "off") != 0;
    } else if (std::strcmp(argv[i], "--swing") == 0 && i + 1 < argc) {
      swing = std::strcmp(argv[++i], "off") != 0;
    } else {
      filters.emplace_back(argv[i]);
    }
  }
  const std::filesystem::path shared = MAMM_SHARED_DATA;
  std::vector<std::filesystem::path> clips;
  for (const auto& e : std::filesystem::recursive_directory_iterator(shared / "motion")) {
    if (e.path().extension() != ".bvh") continue;
    const std::string p = e.path().string();
    if (filters.empty() || std::any_of(filters.begin(), filters.end(), [&](const std::string& f) {
          return p.find(f) != std::string::npos;
        })) {
      clips.push_back(e.path());
    }
  }
  std::sort(clips.begin(), clips.end());
  int runs = 0, bad = 0;
  double worst_height = 0, worst_ratio = 0;
  int worst_pops = 0, worst_flips = 0;
  int hovering = 0;  // outputs with less than 0.8x the original's contact share
  std::printf("%-32s %-12s %4s %5s %5s %8s %8s %7s %7s %6s %6s %6s\n", "clip", "control", "loop",
              "pops", "flips", "root_h", "low_h", "skate", "orig", "ratio", "floor", "o_flr");
  for (const auto& clip : clips) {
    pipeline::PreparedOriginal original;
    try {
      original = pipeline::prepare_original(io::read_bvh(clip.string()), base, clip.string());
      if (!swing) original.swing = {};
    } catch (const std::exception& e) {
      std::printf("%s: skipped (%s)\n", clip.filename().string().c_str(), e.what());
      continue;
    }
    for (const clean_motion::Control& c : clean_motion::controls(base, shared)) {
      for (const bool loop : {false, true}) {
        pipeline::RunOptions o = base;
        o.align.loop = loop;
        const pipeline::Outcome out = pipeline::run_alignment(original, c.control, o);
        ++runs;
        if (!out.ok()) {
          std::printf("%-32s %-12s %4s failed: %s\n", clip.filename().string().c_str(),
                      c.name.c_str(), loop ? "yes" : "no", out.result.message.c_str());
          ++bad;
          continue;
        }
        const motion::PhysicalQuality& p = out.physical;
        const bool clean = p.pops == 0 && p.flips == 0 && p.root_height_outside <= 0.02 &&
                           p.lowest_height_outside <= 0.02 && p.foot_skate_ratio <= 1.2;
        bad += clean ? 0 : 1;
        worst_pops = std::max(worst_pops, p.pops);
        worst_flips = std::max(worst_flips, p.flips);
        worst_height = std::max({worst_height, p.root_height_outside, p.lowest_height_outside});
        if (original.feet.found()) worst_ratio = std::max(worst_ratio, p.foot_skate_ratio);
        if (p.contact_share < 0.8 * p.original_contact_share) ++hovering;
        std::printf("%-32s %-12s %4s %5d %5d %8.4f %8.4f %7.4f %7.4f %6.2f %6.3f %6.3f%s\n",
                    (clip.parent_path().filename() / clip.filename()).string().c_str(),
                    c.name.c_str(), loop ? "yes" : "no", p.pops, p.flips, p.root_height_outside,
                    p.lowest_height_outside, p.foot_skate, p.original_foot_skate,
                    p.foot_skate_ratio, p.contact_share, p.original_contact_share,
                    clean ? "" : "  <-- not clean");
        std::fflush(stdout);
      }
    }
  }
  std::printf(
      "%d alignments, %d not clean; worst: pops %d, flips %d, height outside %.4f, foot skate "
      "ratio %.2f; %d with feet on the floor less than 0.8x as often as the original's\n",
      runs, bad, worst_pops, worst_flips, worst_height, worst_ratio, hovering);
  return 0;
}
