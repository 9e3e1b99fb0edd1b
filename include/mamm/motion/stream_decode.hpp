// Decoding of a feature stream frame by frame (docs/streaming.md): each chunk continues from the
// last decoded frame's heading and ground position, so the frames of all chunks together are
// those motion::decode gives for the whole feature matrix (tests/motion/test_stream_decode.cpp).
#pragma once

#include <Eigen/Core>

#include "mamm/motion/features.hpp"
#include "mamm/motion/motion.hpp"

namespace mamm::motion {

/// Decodes consecutive chunks of one feature sequence (FeatureLayout's columns).
class StreamDecoder {
 public:
  /// `layout`: the original's (its start_position and start_heading place the first frame);
  /// `like`: the skeleton and fps of the output (its frames are not used).
  StreamDecoder(const FeatureLayout& layout, const Motion& like);

  /// The next #rows(features) frames (features: #frames by layout.channels(); throws
  /// std::invalid_argument on another width, as decode does). `report`, when given, receives the
  /// blend check of these frames.
  Motion decode(const Eigen::MatrixXd& features, DecodeReport* report = nullptr);

  int frames() const { return frames_; }  ///< frames decoded so far

 private:
  FeatureLayout layout_;
  Motion like_;
  int frames_ = 0;
  Eigen::RowVectorXd last_;   // the last decoded frame's features
  double heading_ = 0.0;      // its heading ψ, radians (integrated as decode does)
  Eigen::Vector3d position_;  // its root translation
};

}  // namespace mamm::motion
