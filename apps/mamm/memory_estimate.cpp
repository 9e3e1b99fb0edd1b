#include "memory_estimate.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

namespace mamm::cli {

MemoryEstimate estimate_peak_memory(const AlignSize& s) {
  if (s.library) {
    AlignSize dense = s;
    dense.library = false;
    dense.frames_x = std::min(s.frames_x, s.library_budget + 4 * s.patch);
    MemoryEstimate e = estimate_peak_memory(dense);
    const double nx = std::max(0, s.frames_x), c = s.channels, j = s.joints;
    const double held = 8.0 * nx * (c + 7.0 * j);
    // The candidates: at most 50,000 patches of patch x pca doubles, twice (patches, chunk work).
    const double candidates = std::min(nx / 4.0, 50000.0) * s.patch * s.pca_dims;
    const double selection = 8.0 * std::max(nx * (c + s.pca_dims + 8.0), 2.0 * candidates);
    const double sub = 8.0 * dense.frames_x * (c + 7.0 * j);
    e.library_bytes = held + selection;
    e.peak_bytes =
        kBaseBytes +
        kAllocatorSlack *
            (held + std::max(selection, sub + std::max(e.solver_bytes, e.distances_bytes)));
    return e;
  }
  const double px = std::max(0, s.frames_x - s.patch + 1);
  const double py = s.loop ? std::max(0, s.frames_y) : std::max(0, s.frames_y - s.patch + 1);
  const double lx = px + s.soft;
  const double ly = py + s.soft;
  MemoryEstimate e;
  e.solver_bytes = 8.0 * (s.exact ? 6.0 * ly * lx + 2.0 * lx * lx + 2.0 * ly * ly
                                  : 8.0 * ly * lx + 2.0 * lx * lx + ly * ly);
  // patch::distances holds 4 matrices of its output's size at its peak (frame distances, the
  // patch sums, their square roots, the symmetrised copy), 3 for cross distances.
  e.distances_bytes =
      8.0 *
      std::max({4.0 * px * px + py * px,    // D_X: make_stage, quality_reference (final plan alive)
                px * px + 4.0 * py * py,    // D_Y beside D_X in make_stage
                4.5 * py * py + py * px,    // quality: D_Y beside D_X's upper triangle
                py * py + 4.0 * py * px});  // quality: the cross distances
  e.peak_bytes = kBaseBytes + kAllocatorSlack * std::max(e.solver_bytes, e.distances_bytes);
  return e;
}

std::optional<double> parse_megabytes(const std::string& text) {
  double v = 0.0;
  const char* b = text.data();
  const char* e = b + text.size();
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (text.empty() || ec != std::errc() || !std::isfinite(v)) return std::nullopt;
  std::string unit(ptr, e);
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  double scale = 0.0;
  if (unit.empty() || unit == "M" || unit == "MB") {
    scale = 1.0;
  } else if (unit == "G" || unit == "GB") {
    scale = 1024.0;
  } else if (unit == "T" || unit == "TB") {
    scale = 1024.0 * 1024.0;
  } else {
    return std::nullopt;
  }
  return v * scale;
}

double default_max_memory_mb() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return 8192.0;
  return std::floor(static_cast<double>(pages) * static_cast<double>(page_size) / kBytesPerMB /
                    2.0);
}

}  // namespace mamm::cli
