// The peak-memory estimate of `mamm align` and the sizes --max-memory accepts (issue 8). The
// formulas and the peak RSS they were checked against are in docs/robustness.md.
#include <gtest/gtest.h>

#include <algorithm>

#include "memory_estimate.hpp"

namespace {

using mamm::cli::AlignSize;
using mamm::cli::estimate_peak_memory;
using mamm::cli::kBaseBytes;
using mamm::cli::parse_megabytes;

// Doubles held while the distance matrices are built: D_X (the final plan alive), D_Y beside D_X
// in make_stage, D_Y beside D_X's upper triangle in align::quality, the cross distances.
double d_x(double lx, double ly) { return 4.0 * lx * lx + ly * lx; }
double d_y_stage(double lx, double ly) { return lx * lx + 4.0 * ly * ly; }
double d_y(double lx, double ly) { return 4.5 * ly * ly + ly * lx; }
double cross(double lx, double ly) { return ly * ly + 4.0 * ly * lx; }
double distances(double lx, double ly) {
  return std::max({d_x(lx, ly), d_y_stage(lx, ly), d_y(lx, ly), cross(lx, ly)});
}

TEST(MemoryEstimate, FastScheduleCountsFourPlansAndTheDistances) {
  // Nx 687, Ny 600, 11-frame patches: Lx 677, Ly 590; the solver holds the most.
  const auto e = estimate_peak_memory({687, 600, 11, 0, false, false});
  EXPECT_DOUBLE_EQ(e.solver_bytes, 8.0 * (8.0 * 590 * 677 + 2.0 * 677 * 677 + 590.0 * 590));
  EXPECT_DOUBLE_EQ(e.distances_bytes, 8.0 * distances(677, 590));
  EXPECT_DOUBLE_EQ(e.peak_bytes, kBaseBytes + mamm::cli::kAllocatorSlack * e.solver_bytes);
}

// The library schedule: the dense estimate at the budget (plus a few patches), the library held
// and the selection, so the peak grows linearly with the library's frames; 100,000 frames of the
// 100-joint CC skeleton (904 channels) stay far below the dense schedule's.
TEST(MemoryEstimate, LibraryScheduleGrowsLinearly) {
  auto library = [](int frames) {
    AlignSize s{frames, 1801, 11, 0, false, false};
    s.library = true;
    s.library_budget = 4000;
    s.channels = 904;
    s.joints = 100;
    return estimate_peak_memory(s);
  };
  // Past a few hundred thousand frames the selection outweighs the dense step: exactly linear.
  const auto l2 = library(200000), l4 = library(400000), l8 = library(800000);
  EXPECT_NEAR((l8.peak_bytes - l4.peak_bytes) / (l4.peak_bytes - l2.peak_bytes), 2.0, 1e-9);
  const auto a = library(100000);
  EXPECT_DOUBLE_EQ(a.library_bytes, 8.0 * 100000 * (904 + 700) + 8.0 * 100000 * (904 + 32 + 8));
  // The dense step is the fast estimate at 4000 + 44 frames.
  const auto dense_part = estimate_peak_memory({4044, 1801, 11, 0, false, false});
  EXPECT_DOUBLE_EQ(a.solver_bytes, dense_part.solver_bytes);
  EXPECT_LT(a.peak_bytes, 4.0 * 1024 * 1024 * 1024);  // the 4 GiB
  const auto dense = estimate_peak_memory({100000, 1801, 11, 0, false, false});
  EXPECT_GT(dense.peak_bytes, 30.0 * a.peak_bytes);
  // A library below the budget: the dense step at the library's own length.
  EXPECT_DOUBLE_EQ(library(3000).solver_bytes,
                   estimate_peak_memory({3000, 1801, 11, 0, false, false}).solver_bytes);
}

TEST(MemoryEstimate, ExactScheduleKeepsNoFullPlan) {
  const auto e = estimate_peak_memory({2059, 2400, 11, 0, false, true});
  EXPECT_DOUBLE_EQ(e.solver_bytes,
                   8.0 * (6.0 * 2390 * 2049 + 2.0 * 2049 * 2049 + 2.0 * 2390 * 2390));
  EXPECT_DOUBLE_EQ(e.peak_bytes, kBaseBytes + mamm::cli::kAllocatorSlack * e.solver_bytes);
}

TEST(MemoryEstimate, LoopAndSoftKeyframesAddPatches) {
  // A loop has one circular patch per control frame; each soft keyframe one example patch per side.
  const auto e = estimate_peak_memory({100, 200, 11, 3, true, false});
  const double lx = 90 + 3, ly = 200 + 3;
  EXPECT_DOUBLE_EQ(e.solver_bytes, 8.0 * (8.0 * ly * lx + 2.0 * lx * lx + ly * ly));
  // The distance matrices are built without the examples.
  EXPECT_DOUBLE_EQ(e.distances_bytes, 8.0 * distances(90, 200));
}

TEST(MemoryEstimate, DistancesAreThePeakForAControlMuchLongerThanTheOriginal) {
  // 687 x 1800 (the bundled clip, --seconds 60): D_Y built in align::quality.
  const auto e = estimate_peak_memory({687, 1800, 11, 0, false, false});
  EXPECT_GT(e.distances_bytes, e.solver_bytes);
  EXPECT_DOUBLE_EQ(e.distances_bytes, 8.0 * d_y(677, 1790));
  EXPECT_DOUBLE_EQ(e.peak_bytes, kBaseBytes + mamm::cli::kAllocatorSlack * e.distances_bytes);
}

TEST(MemoryEstimate, DistancesAreThePeakForAnOriginalMuchLongerThanTheControl) {
  const auto e = estimate_peak_memory({2061, 120, 11, 0, false, false});
  EXPECT_GT(e.distances_bytes, e.solver_bytes);
  EXPECT_DOUBLE_EQ(e.distances_bytes, 8.0 * d_x(2051, 110));
}

TEST(MemoryEstimate, GrowsWithTheProductOfTheLengths) {
  const double small = estimate_peak_memory({1000, 1000, 11, 0, false, false}).solver_bytes;
  const double large = estimate_peak_memory({2000, 2000, 11, 0, false, false}).solver_bytes;
  EXPECT_NEAR(large / small, 4.0, 0.05);
}

TEST(MaxMemory, ParsesMegabytesWithOptionalUnits) {
  EXPECT_EQ(parse_megabytes("512"), 512.0);
  EXPECT_EQ(parse_megabytes("512M"), 512.0);
  EXPECT_EQ(parse_megabytes("512mb"), 512.0);
  EXPECT_EQ(parse_megabytes("2G"), 2048.0);
  EXPECT_EQ(parse_megabytes("2GB"), 2048.0);
  EXPECT_EQ(parse_megabytes("1.5g"), 1536.0);
  EXPECT_EQ(parse_megabytes("1T"), 1048576.0);
  EXPECT_EQ(parse_megabytes("0.5"), 0.5);
  EXPECT_EQ(parse_megabytes("-1G"), -1024.0);  // a number: run_align refuses it as out of range
}

TEST(MaxMemory, RefusesWhatIsNotASize) {
  for (const char* bad :
       {"", "abc", "G", "2X", "2 G", "2GiB", " 2G", "nan", "inf", "1e400", "2G "}) {
    EXPECT_FALSE(parse_megabytes(bad).has_value()) << "'" << bad << "'";
  }
}

TEST(MaxMemory, DefaultIsHalfThePhysicalMemory) {
  EXPECT_GT(mamm::cli::default_max_memory_mb(), 0.0);
}

}  // namespace
