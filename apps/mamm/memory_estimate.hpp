// Peak memory of one `mamm align` run, estimated before it starts (issue 8: --max-memory), and
// the size arguments of --max-memory. Pure functions; docs/robustness.md has the derivation and
// the measured peak RSS it was checked against.
#pragma once

#include <optional>
#include <string>

namespace mamm::cli {

/// What the peak depends on: the frames at the working rate after --range/--trim/--seconds.
struct AlignSize {
  int frames_x = 0;  ///< the original's frames (Nx)
  int frames_y = 0;  ///< the control's frames (Ny): the output's length
  int patch = 11;
  int soft = 0;        ///< soft keyframes (each adds one example patch to both sides)
  bool loop = false;   ///< circular control patches: Ny of them instead of Ny - patch + 1
  bool exact = false;  ///< the exact schedule (else fast)
  /// The library schedule (pipeline::effective_schedule): the dense fast step runs on at most
  /// library_budget frames selected from the library; then `channels` and `joints` size the
  /// library itself, which the estimate counts (it grows linearly with frames_x).
  bool library = false;
  int library_budget = 4000;
  int channels = 0;  ///< feature channels C of the original
  int joints = 0;    ///< the skeleton's joints
  int pca_dims = 32;
};

/// Bytes of one MB as printed and parsed here (2^20, as /usr/bin/time's kbytes are 2^10).
constexpr double kBytesPerMB = 1024.0 * 1024.0;

/// What a run holds besides the plans and distance matrices: the process, the clip and its
/// features.
constexpr double kBaseBytes = 18.0 * kBytesPerMB;

/// glibc keeps freed plan-sized blocks of the earlier stages in its heap: measured peak RSS was up
/// to 1.28 times the matrices' bytes + kBaseBytes, 1.10 for the larger runs (docs/robustness.md).
constexpr double kAllocatorSlack = 1.10;

struct MemoryEstimate {
  /// Library schedule only (else 0): the library held (X, translations, rotations: 8 Nx (C + 7 J))
  /// and the selection's peak beside it (the centred copy and range finder of the principal
  /// coordinates, 8 Nx (C + pca + 8), or the candidate patches and their k-means).
  double library_bytes = 0;
  double solver_bytes = 0;     ///< align::align's solves in the last (full-length) stage
  double distances_bytes = 0;  ///< building patch-distance matrices (make_stage, align::quality)
  double peak_bytes = 0;       ///< kBaseBytes + kAllocatorSlack x the larger of the two
};

/// In doubles, with Lx = Nx - patch + 1 + soft and Ly = Ny - patch + 1 + soft (Ny + soft with
/// loop), and lx, ly the same without the soft examples:
///   solver, fast:  8 Ly Lx + 2 Lx^2 + Ly^2      (4 plans, D_X, D_X.^2, D_Y)
///   solver, exact: 6 Ly Lx + 2 Lx^2 + 2 Ly^2
///   distances:     the largest of 4 lx^2 + ly lx, lx^2 + 4 ly^2, 4.5 ly^2 + ly lx, ly^2 + 4 ly lx
/// (patch::distances holds 4 matrices of its size while it builds a self-distance matrix: frame
/// distances, the patch sums, their square roots and a symmetrised copy; align::align builds D_X
/// then D_Y per stage, align::quality D_X, D_X', D_Y and the cross distances while the final plan
/// is alive). The distances term is the peak when the control is about twice the original's
/// length or more, or the original 3.6 times the control's. Matches src/align at 5a2109a.
/// Library schedule: kBaseBytes + kAllocatorSlack (library_bytes + the larger of the dense
/// fast estimate (solver, distances) at min(Nx, library_budget + 4 patch) frames plus that
/// sub-library's copy), so the peak grows linearly in Nx.
MemoryEstimate estimate_peak_memory(const AlignSize& size);

/// "512", "512M", "512MB", "2G", "2GB", "1.5G", "1T" (case-insensitive unit; MB when none) in MB;
/// nullopt when it is not a finite number with one of those units.
std::optional<double> parse_megabytes(const std::string& text);

/// The default --max-memory in MB: half of the physical memory (sysconf), 8192 when unknown.
double default_max_memory_mb();

}  // namespace mamm::cli
