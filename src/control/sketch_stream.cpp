#include "mamm/control/sketch_stream.hpp"

#include <algorithm>
#include <vector>

namespace mamm::control {

Eigen::MatrixXd SketchStream::add(double x, double y, double t) {
  if (!started_) {
    t0_ = t_ = t;
    x_ = x;
    y_ = y;
    started_ = true;
  }
  // Frames at or before this point's time, between the previous point and this one.
  std::vector<Eigen::RowVector2d> rows;
  for (;; ++next_) {
    const double tk = t0_ + static_cast<double>(next_) / fps_;
    if (tk > t + 1e-9) break;
    const double w = t > t_ ? std::clamp((tk - t_) / (t - t_), 0.0, 1.0) : 1.0;
    rows.emplace_back(x_ + w * (x - x_), y_ + w * (y - y_));
  }
  x_ = x;
  y_ = y;
  t_ = t;
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), 2);
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = rows[i];
  return out;
}

}  // namespace mamm::control
