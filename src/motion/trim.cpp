#include "mamm/motion/trim.hpp"

#include <algorithm>
#include <vector>

#include "mamm/motion/forward_kinematics.hpp"

namespace mamm::motion {

int leading_outliers(const Motion& motion) {
  const int n = motion.frames();
  if (n < 4) return 0;
  const Eigen::MatrixXd p = forward_kinematics(motion);
  const int nj = motion.joints();
  std::vector<double> jump(n - 1);
  for (int f = 0; f + 1 < n; ++f) {
    double m = 0.0;
    for (int j = 0; j < nj; ++j)
      m = std::max(m, (p.block<1, 3>(f + 1, 3 * j) - p.block<1, 3>(f, 3 * j)).norm());
    jump[f] = m;
  }
  std::vector<double> sorted = jump;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                   sorted.end());
  const double threshold =
      std::max(10.0 * sorted[sorted.size() / 2], 1e-3 * motion.skeleton.rest_extent());
  int count = 0;
  while (count < std::min(10, n - 2) && jump[count] > threshold) ++count;
  return count;
}

Motion drop_leading(const Motion& motion, int count) {
  Motion out = motion;
  count = std::clamp(count, 0, motion.frames());
  const int n = motion.frames() - count;
  out.translations = motion.translations.bottomRows(n);
  out.rotations.assign(motion.rotations.begin() + static_cast<long>(count) * motion.joints(),
                       motion.rotations.end());
  return out;
}

}  // namespace mamm::motion
