#include "mamm/motion/up_axis.hpp"

#include <algorithm>
#include <array>
#include <vector>

#include "mamm/motion/feet.hpp"
#include "mamm/motion/forward_kinematics.hpp"

namespace mamm::motion {

// Guess: the axis along which the body's extent is largest in the median frame. Its sign: when
// the legs are found (find_feet: by names, or by topology), the side on which the hips are above
// the ankles in the median frame; otherwise the side on which the pelvis (the top branching joint:
// the first with two or more children) is farther from the lowest joint, as hips sit higher above
// the feet than the head above the hips in most poses (not in a Character Creator clip with the
// arms raised, cmu_cc_library/001_14, which the legs decide).
UpAxis guess_up_axis(const Skeleton& skel, const Eigen::MatrixXd& fk) {
  std::vector<int> children(skel.joints.size(), 0);
  for (const Joint& j : skel.joints) {
    if (j.parent >= 0) ++children[j.parent];
  }
  int pelvis = 0;
  for (int j = 0; j < skel.size(); ++j) {
    if (children[j] >= 2) {
      pelvis = j;
      break;
    }
  }
  const int nf = static_cast<int>(fk.rows());
  const int nj = static_cast<int>(fk.cols() / 3);
  UpAxis up;
  std::array<std::vector<double>, 3> extent, below, above;
  for (int f = 0; f < nf; f += std::max(1, nf / 200)) {
    for (int a = 0; a < 3; ++a) {
      double lo = fk(f, a), hi = fk(f, a);
      for (int j = 1; j < nj; ++j) {
        lo = std::min(lo, fk(f, 3 * j + a));
        hi = std::max(hi, fk(f, 3 * j + a));
      }
      extent[a].push_back(hi - lo);
      below[a].push_back(fk(f, 3 * pelvis + a) - lo);
      above[a].push_back(hi - fk(f, 3 * pelvis + a));
    }
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  double best = -1.0;
  for (int a = 0; a < 3; ++a) {
    const double e = median(extent[a]);
    if (e > best) {
      best = e;
      up.axis = a;
    }
  }
  up.positive = true;
  const Feet feet = find_feet(skel, up);
  if (!feet.legs.empty() && nf > 0) {
    std::vector<double> hip_over_ankle;
    for (int f = 0; f < nf; f += std::max(1, nf / 200)) {
      double d = 0.0;
      for (const Leg& leg : feet.legs)
        d += fk(f, 3 * leg.hip + up.axis) - fk(f, 3 * leg.ankle + up.axis);
      hip_over_ankle.push_back(d);
    }
    const double m = median(hip_over_ankle);
    if (m != 0.0) {
      up.positive = m > 0.0;
      return up;
    }
  }
  up.positive = median(below[up.axis]) >= median(above[up.axis]);
  return up;
}

UpAxis guess_up_axis(const Motion& motion) {
  return guess_up_axis(motion.skeleton, forward_kinematics(motion));
}

}  // namespace mamm::motion
