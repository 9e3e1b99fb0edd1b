#include "mamm/motion/features.hpp"

#include <cmath>
#include <stdexcept>

#include "mamm/motion/rotation.hpp"

namespace mamm::motion {

FeatureLayout feature_layout(const Motion& motion) {
  FeatureLayout layout;
  for (int j = 0; j < motion.joints(); ++j) {
    if (motion.skeleton.joints[j].has_rotation()) layout.rotation_joints.push_back(j);
  }
  // GenMM's scale: root displacements commensurate with rotation-matrix entries.
  const double m = std::ceil(motion.skeleton.max_offset_length());
  layout.position_scale = m > 0.0 ? 1.0 / m : 1.0;
  if (motion.frames() > 0) layout.start_position = motion.translation(0, 0);
  return layout;
}

Eigen::MatrixXd encode(const Motion& motion, const FeatureLayout& layout) {
  const int nf = motion.frames();
  Eigen::MatrixXd x(nf, layout.channels());
  for (int f = 0; f < nf; ++f) {
    if (f > 0) {
      x.block<1, 3>(f, 0) =
          layout.position_scale * (motion.translation(f, 0) - motion.translation(f - 1, 0)).transpose();
    }
    for (size_t r = 0; r < layout.rotation_joints.size(); ++r) {
      const Eigen::Matrix3d m = motion.rotation(f, layout.rotation_joints[r]).toRotationMatrix();
      for (int a = 0; a < 3; ++a) {
        x.block<1, 3>(f, 3 + 9 * static_cast<int>(r) + 3 * a) = m.row(a);
      }
    }
  }
  if (nf > 0) {
    if (nf > 1) {
      x.block<1, 3>(0, 0) = x.block<1, 3>(1, 0);
    } else {
      x.block<1, 3>(0, 0).setZero();
    }
  }
  return x;
}

Motion decode(const Eigen::MatrixXd& features, const FeatureLayout& layout, const Motion& like) {
  if (features.cols() != layout.channels()) {
    throw std::invalid_argument("decode: feature matrix has " + std::to_string(features.cols()) +
                                " columns, the layout expects " + std::to_string(layout.channels()));
  }
  Motion out;
  out.skeleton = like.skeleton;
  out.fps = like.fps;
  const int nf = static_cast<int>(features.rows());
  out.resize(nf);
  Eigen::Vector3d root = layout.start_position;
  for (int f = 0; f < nf; ++f) {
    if (f > 0) root += features.block<1, 3>(f, 0).transpose() / layout.position_scale;
    out.translations.block<1, 3>(f, 0) = root.transpose();
    for (size_t r = 0; r < layout.rotation_joints.size(); ++r) {
      Eigen::Matrix3d m;
      for (int a = 0; a < 3; ++a) m.row(a) = features.block<1, 3>(f, 3 + 9 * static_cast<int>(r) + 3 * a);
      out.rotation(f, layout.rotation_joints[r]) = Eigen::Quaterniond(nearest_rotation(m));
    }
  }
  return out;
}

}  // namespace mamm::motion
