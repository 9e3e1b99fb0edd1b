#include "mamm/motion/forward_kinematics.hpp"

#include <vector>

namespace mamm::motion {

Eigen::MatrixXd forward_kinematics(const Motion& motion) {
  const int nj = motion.joints();
  const int nf = motion.frames();
  Eigen::MatrixXd out(nf, 3 * nj);
  std::vector<Eigen::Matrix3d> global(nj);
  for (int f = 0; f < nf; ++f) {
    for (int j = 0; j < nj; ++j) {
      const int p = motion.skeleton.joints[j].parent;
      const Eigen::Matrix3d local = motion.rotation(f, j).toRotationMatrix();
      const Eigen::Vector3d t = motion.translation(f, j);
      if (p < 0) {
        global[j] = local;
        out.block<1, 3>(f, 3 * j) = t.transpose();
      } else {
        global[j] = global[p] * local;
        out.block<1, 3>(f, 3 * j) = out.block<1, 3>(f, 3 * p) + (global[p] * t).transpose();
      }
    }
  }
  return out;
}

Eigen::MatrixXd end_site_positions(const Motion& motion) {
  const int nj = motion.joints();
  const int nf = motion.frames();
  std::vector<int> ends;
  for (int j = 0; j < nj; ++j) {
    if (motion.skeleton.joints[j].end_site) ends.push_back(j);
  }
  const Eigen::MatrixXd joints = forward_kinematics(motion);
  Eigen::MatrixXd out(nf, 3 * static_cast<int>(ends.size()));
  std::vector<Eigen::Matrix3d> global(nj);
  for (int f = 0; f < nf; ++f) {
    for (int j = 0; j < nj; ++j) {
      const int p = motion.skeleton.joints[j].parent;
      const Eigen::Matrix3d local = motion.rotation(f, j).toRotationMatrix();
      global[j] = p < 0 ? local : global[p] * local;
    }
    for (size_t e = 0; e < ends.size(); ++e) {
      const int j = ends[e];
      const Eigen::Vector3d pj = joints.block<1, 3>(f, 3 * j).transpose();
      out.block<1, 3>(f, 3 * static_cast<int>(e)) =
          (pj + global[j] * *motion.skeleton.joints[j].end_site).transpose();
    }
  }
  return out;
}

}  // namespace mamm::motion
