// PNG line plots of sequences.
#pragma once

#include <Eigen/Core>
#include <string>

namespace mamm::report {

/// An RGB PNG, `width` by `height` pixels, of each column of Y (#frames by #dims) as a line over
/// frames (x axis), all columns on one shared y scale with a light frame and zero line; up to 8
/// colours, cycling. Returns the PNG bytes.
std::string line_plot_png(const Eigen::MatrixXd& Y, int width = 900, int height = 300);

/// Writes line_plot_png(Y) to `path` atomically; throws io::IoError.
void write_line_plot(const std::string& path, const Eigen::MatrixXd& Y);

}  // namespace mamm::report
