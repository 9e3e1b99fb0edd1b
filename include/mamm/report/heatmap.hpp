// PNG heat maps of distance matrices and plans.
#pragma once

#include <Eigen/Core>
#include <string>

namespace mamm::report {

/// What a labelled heat map says around the matrix (ASCII; other bytes are drawn as '?').
struct HeatmapLabels {
  std::string title;            ///< above the matrix, e.g. "D_Y: control patch distances"
  std::string rows = "row";     ///< the vertical axis, e.g. "output patch"
  std::string cols = "column";  ///< the horizontal axis, e.g. "original patch"
};

/// Encodes M (rows top to bottom) as an 8-bit RGB PNG with a perceptual dark-to-bright colour map,
/// scaled from min to max (a constant matrix is mid-grey); each entry is `scale` pixels square
/// (0 = pick so that the image is at most 1024 pixels wide). Returns the PNG bytes.
std::string heatmap_png(const Eigen::MatrixXd& M, int scale = 0);

/// The heat map of heatmap_png(M, scale) on a white page with the title above it, the row and
/// column indices (0-based, at round steps) as ticks on the left and bottom edges with the axis
/// names, and a colour bar on the right labelled with M's minimum and maximum. The matrix is at
/// least 256 pixels on its longer side (scale 0 picks `scale` so, at most 1024).
std::string heatmap_png(const Eigen::MatrixXd& M, const HeatmapLabels& labels, int scale = 0);

/// Writes heatmap_png(M) to `path` through a temporary file and a rename; throws io::IoError.
void write_heatmap(const std::string& path, const Eigen::MatrixXd& M);

/// Writes heatmap_png(M, labels) to `path` through a temporary file and a rename; throws
/// io::IoError.
void write_heatmap(const std::string& path, const Eigen::MatrixXd& M, const HeatmapLabels& labels);

}  // namespace mamm::report
