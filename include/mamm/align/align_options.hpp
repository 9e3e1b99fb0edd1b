// Options of the MAMM alignment (ALGORITHM.md §3-4).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace mamm::align {

/// How patch distances are scaled before the solver sees them.
enum class Normalization {
  Max,   ///< divide by the largest distance (recommended: mean gave ~3x more frozen frames)
  Mean,  ///< divide by the mean off-diagonal distance
};

/// "max" or "mean".
const char* to_string(Normalization n);
/// The normalisation named by to_string; nullopt for any other text.
std::optional<Normalization> parse_normalization(std::string_view text);

/// How much work the alignment does (ALGORITHM.md §8).
enum class Schedule {
  /// The paper's schedule, every solve in full: the reference every faster mode is compared with.
  Exact,
  /// The default: GW products through low-rank factors of D_Y and D_X, and from the third stage
  /// on a full solve every third round, the rounds between reusing its plan corrected exactly for
  /// the change in the W cost (no GW gradient evaluated).
  Fast,
  /// For libraries of many frames (docs/libraries.md, "The library schedule"): a coarse solve
  /// against k-means representatives of the library's patches selects about `library_budget`
  /// frames (select_library), then the fast schedule aligns to those. The selection is
  /// pipeline::run_alignment's; align() itself runs it as Schedule::Fast on the X it is given.
  Library,
};

/// "exact", "fast" or "library".
const char* to_string(Schedule s);
/// The schedule named by to_string; nullopt for any other text.
std::optional<Schedule> parse_schedule(std::string_view text);

/// The solver's floating-point type (distances, factors, costs and plans inside solve_fsugw; the
/// patches, blends and output are always double).
enum class Precision {
  /// Single for Schedule::Fast, double for Schedule::Exact (the reference stays in double).
  Auto,
  Single,
  Double,
};

/// "auto", "single" or "double".
const char* to_string(Precision p);
/// The precision named by to_string; nullopt for any other text.
std::optional<Precision> parse_precision(std::string_view text);

/// Settings of align(). Every default here is the one the CLI's --help and the report print.
struct AlignOptions {
  /// GW weight against the W (fidelity) term, in [0, 1]. Default: 0.8.
  double alpha = 0.8;
  /// Weight of the soft KL column marginal (coverage of the original), >= 0; +infinity is the
  /// balanced limit. Default: 0.05.
  double lambda = 0.05;
  /// Entropy weight, > 0, acting per control patch (epsilon_eff = epsilon / #patches_y).
  /// Default: 1.0.
  double epsilon = 1.0;
  /// Coarse-to-fine stages, 1 to 12; the coarsest is about 4x shorter than the final length.
  /// Default: 6.
  int stages = 6;
  /// Rounds of extract -> solve -> blend per stage, >= 1. Default: 20.
  int rounds = 20;
  /// Frames per patch, odd, 3 to 61. Default: 11.
  int patch = 11;
  /// Patch-distance normalisation. Default: Normalization::Max.
  Normalization normalize = Normalization::Max;
  /// Mirror-descent iterations per solve, >= 1. Default: 25.
  int solver_iterations = 25;
  /// Infinite loop: circular patches for the output and the control, circular blend. Default:
  /// false.
  bool loop = false;
  /// Work schedule. Default: Schedule::Fast.
  Schedule schedule = Schedule::Fast;
  /// Fast schedule: rank of the factors of D_X and of D_Y, 1 to 256. Defaults: 16, 32.
  int rank_x = 16;
  int rank_y = 32;
  /// Fast schedule: principal coordinates of the original's frames used for distances, 1 to 1024.
  /// Default: 32.
  int pca_dims = 32;
  /// Solver precision. Default: Precision::Auto (single with the fast schedule: half the memory
  /// traffic and twice the SIMD width; the quality figures agree with double to 3 decimals,
  /// bench_quality).
  Precision precision = Precision::Auto;
  /// Library schedule: frames of the library the dense fast alignment sees, 200 to 100000.
  /// Default: 4000 (docs/libraries.md has the measurements behind it).
  int library_budget = 4000;
  /// Whether solves run in single precision under these options.
  bool single_precision() const {
    return precision == Precision::Single ||
           (precision == Precision::Auto && schedule != Schedule::Exact);
  }
  /// Threads for the whole alignment (the solver's plan-sized work, FsugwOptions::threads, the W
  /// cost, the blend and each stage's set-up), 0 to 64: 0 is one per core
  /// (std::thread::hardware_concurrency(), at most 8). The output is bit-identical for every
  /// count. Default: 0.
  int threads = 0;
  /// `threads`, with 0 resolved to the core count (at most 8).
  int thread_count() const;

  /// Empty when every member is in range, else one message per bad member joined by "; ".
  std::string validate() const;
};

}  // namespace mamm::align
