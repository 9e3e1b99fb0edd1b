// PNG heat maps of distance matrices and plans.
#pragma once

#include <Eigen/Core>
#include <string>

namespace mamm::report {

/// Encodes M (rows top to bottom) as an 8-bit RGB PNG with a perceptual dark-to-bright colour map,
/// scaled from min to max (a constant matrix is mid-grey); each entry is `scale` pixels square
/// (0 = pick so that the image is at most 1024 pixels wide). Returns the PNG bytes.
std::string heatmap_png(const Eigen::MatrixXd& M, int scale = 0);

/// Writes heatmap_png(M) to `path` through a temporary file and a rename; throws io::IoError.
void write_heatmap(const std::string& path, const Eigen::MatrixXd& M);

}  // namespace mamm::report
