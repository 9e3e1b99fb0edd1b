#include "mamm/motion/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mamm/motion/motion.hpp"

namespace mamm::motion {

const char* channel_name(Channel c) {
  switch (c) {
    case Channel::Xposition:
      return "Xposition";
    case Channel::Yposition:
      return "Yposition";
    case Channel::Zposition:
      return "Zposition";
    case Channel::Xrotation:
      return "Xrotation";
    case Channel::Yrotation:
      return "Yrotation";
    case Channel::Zrotation:
      return "Zrotation";
  }
  return "?";
}

bool is_rotation(Channel c) {
  return c == Channel::Xrotation || c == Channel::Yrotation || c == Channel::Zrotation;
}

int channel_axis(Channel c) {
  switch (c) {
    case Channel::Xposition:
    case Channel::Xrotation:
      return 0;
    case Channel::Yposition:
    case Channel::Yrotation:
      return 1;
    case Channel::Zposition:
    case Channel::Zrotation:
      return 2;
  }
  return 0;
}

bool Joint::has_rotation() const {
  return std::any_of(channels.begin(), channels.end(), is_rotation);
}

bool Joint::has_position() const {
  return std::any_of(channels.begin(), channels.end(), [](Channel c) { return !is_rotation(c); });
}

std::vector<int> Joint::rotation_axes() const {
  std::vector<int> axes;
  for (Channel c : channels) {
    if (is_rotation(c)) axes.push_back(channel_axis(c));
  }
  return axes;
}

int Skeleton::channel_count() const {
  int n = 0;
  for (const Joint& j : joints) n += static_cast<int>(j.channels.size());
  return n;
}

int Skeleton::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i) {
    if (joints[i].name == name) return i;
  }
  return -1;
}

double Skeleton::rest_extent() const {
  if (joints.empty()) return 1e-9;
  std::vector<Eigen::Vector3d> pos(joints.size());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  auto include = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (size_t i = 0; i < joints.size(); ++i) {
    const Joint& j = joints[i];
    pos[i] = j.parent < 0 ? Eigen::Vector3d(j.offset) : Eigen::Vector3d(pos[j.parent] + j.offset);
    include(pos[i]);
    if (j.end_site) include(pos[i] + *j.end_site);
  }
  return std::max((hi - lo).maxCoeff(), 1e-9);
}

double Skeleton::max_offset_length() const {
  double m = 0.0;
  for (const Joint& j : joints) {
    m = std::max(m, j.offset.norm());
    if (j.end_site) m = std::max(m, j.end_site->norm());
  }
  return m;
}

std::string Skeleton::validate() const {
  if (joints.empty()) return "the skeleton has no joints";
  if (joints[0].parent != -1) return "joint 0 ('" + joints[0].name + "') must be the root";
  for (int i = 0; i < size(); ++i) {
    const Joint& j = joints[i];
    if (i > 0 && (j.parent < 0 || j.parent >= i)) {
      return "joint '" + j.name + "' must have a parent that precedes it";
    }
    if (!j.offset.allFinite()) return "joint '" + j.name + "' has a non-finite OFFSET";
    bool seen[6] = {false, false, false, false, false, false};
    for (Channel c : j.channels) {
      if (seen[static_cast<int>(c)]) {
        return "joint '" + j.name + "' lists channel " + channel_name(c) + " twice";
      }
      seen[static_cast<int>(c)] = true;
    }
  }
  return {};
}

void Motion::resize(int frame_count) {
  const int n = joints();
  translations.resize(frame_count, 3 * n);
  for (int j = 0; j < n; ++j) {
    translations.middleCols<3>(3 * j).rowwise() = skeleton.joints[j].offset.transpose();
  }
  rotations.assign(static_cast<size_t>(frame_count) * n, Eigen::Quaterniond::Identity());
}

}  // namespace mamm::motion
