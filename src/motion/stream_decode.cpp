#include "mamm/motion/stream_decode.hpp"

#include <cmath>

#include "angle.hpp"

namespace mamm::motion {
StreamDecoder::StreamDecoder(const FeatureLayout& layout, const Motion& like)
    : layout_(layout), like_(like) {
  like_.resize(0);
  heading_ = layout.start_heading;
  position_ = layout.start_position;
}

Motion StreamDecoder::decode(const Eigen::MatrixXd& features, DecodeReport* report) {
  const int n = static_cast<int>(features.rows());
  if (n == 0 || features.cols() != layout_.channels()) {
    if (features.cols() != layout_.channels()) return motion::decode(features, layout_, like_);
    Motion empty = like_;
    empty.resize(0);
    if (report != nullptr) *report = DecodeReport{};
    return empty;
  }
  Motion out;
  if (frames_ == 0) {
    out = motion::decode(features, layout_, like_, report);
  } else {
    // The chunk after the last decoded frame: decode integrates from its first row's heading and
    // ground position, so that row goes first (decoded again, identically) and is dropped.
    Eigen::MatrixXd with_last(n + 1, features.cols());
    with_last.row(0) = last_;
    with_last.bottomRows(n) = features;
    FeatureLayout l = layout_;
    l.start_heading = heading_;
    l.start_position = position_;
    DecodeReport rep;
    const Motion both = motion::decode(with_last, l, like_, &rep);
    out.skeleton = both.skeleton;
    out.fps = both.fps;
    out.translations = both.translations.bottomRows(n);
    const size_t j = static_cast<size_t>(both.joints());
    out.rotations.assign(both.rotations.begin() + static_cast<std::ptrdiff_t>(j),
                         both.rotations.end());
    if (report != nullptr) {
      *report = rep;
      if (report->worst_frame >= 0) report->worst_frame = std::max(0, report->worst_frame - 1);
    }
  }
  // The state after the chunk's last frame, integrated as decode does.
  for (int f = frames_ == 0 ? 1 : 0; f < n; ++f)
    heading_ = wrap_angle(heading_ + features(f, 3) / layout_.heading_weight);
  position_ = out.translation(n - 1, 0);
  last_ = features.row(n - 1);
  frames_ += n;
  return out;
}

}  // namespace mamm::motion
