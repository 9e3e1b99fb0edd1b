#include "mamm/motion/physical_quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/motion/features.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/pose_speed.hpp"

namespace mamm::motion {

namespace {

// A vector with its up component removed.
Eigen::Vector3d ground(Eigen::Vector3d v, const UpAxis& up) {
  v[up.axis] = 0.0;
  return v;
}

Eigen::Vector3d at(const Eigen::MatrixXd& fk, int f, int j) {
  return fk.block<1, 3>(f, 3 * j).transpose();
}

double up_value(const Eigen::Vector3d& p, const UpAxis& up) {
  return up.positive ? p[up.axis] : -p[up.axis];
}

// Per frame, the hips' left-right axis on the ground plane (the first two legs' hip joints), or
// the root's rotated local X axis when there are no two legs.
std::vector<Eigen::Vector3d> headings(const Motion& m, const Eigen::MatrixXd& fk, const Feet& feet,
                                      const UpAxis& up) {
  std::vector<Eigen::Vector3d> out(static_cast<size_t>(m.frames()));
  const bool hips = feet.legs.size() >= 2 && feet.legs[0].hip >= 0 && feet.legs[1].hip >= 0 &&
                    feet.legs[0].hip < m.joints() && feet.legs[1].hip < m.joints();
  for (int f = 0; f < m.frames(); ++f) {
    const Eigen::Vector3d axis =
        hips ? Eigen::Vector3d(at(fk, f, feet.legs[0].hip) - at(fk, f, feet.legs[1].hip))
             : Eigen::Vector3d(m.rotation(f, 0) * Eigen::Vector3d::UnitX());
    out[static_cast<size_t>(f)] = ground(axis, up);
  }
  return out;
}

// Angle in degrees between two ground-plane directions; 0 when either is degenerate.
double turn_degrees(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return 0.0;
  const double c = std::clamp(a.dot(b) / (na * nb), -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

// Per frame, the root's height and the lowest height over joints and end sites.
void heights(const Motion& m, const Eigen::MatrixXd& fk, const UpAxis& up,
             std::vector<double>& root, std::vector<double>& lowest) {
  const Eigen::MatrixXd ends = end_site_positions(m);
  root.assign(static_cast<size_t>(m.frames()), 0.0);
  lowest.assign(static_cast<size_t>(m.frames()), 0.0);
  for (int f = 0; f < m.frames(); ++f) {
    double lo = std::numeric_limits<double>::infinity();
    for (int j = 0; j < m.joints(); ++j) lo = std::min(lo, up_value(at(fk, f, j), up));
    for (int e = 0; e < ends.cols() / 3; ++e) lo = std::min(lo, up_value(at(ends, f, e), up));
    root[static_cast<size_t>(f)] = m.joints() > 0 ? up_value(at(fk, f, 0), up) : 0.0;
    lowest[static_cast<size_t>(f)] = std::isfinite(lo) ? lo : 0.0;
  }
}

// The largest distance of `values` outside [lo, hi].
double outside(const std::vector<double>& values, double lo, double hi) {
  double out = 0.0;
  for (double v : values) out = std::max({out, v - hi, lo - v});
  return out;
}

struct Skate {
  double speed = 0.0;  // mean ground-plane speed in contact, file units per second
  double share = 0.0;  // pairs in contact / pairs
};

// Mean ground-plane speed (file units per second) of the contact joints over consecutive frame
// pairs where both frames are at most `max_height` high, and the share of pairs that are.
// Pairs (f - 1, f) with joined[f] == 0 are left out (a library's clip boundaries; empty: none).
Skate foot_skate(const Motion& m, const Eigen::MatrixXd& fk, const std::vector<int>& joints,
                 const UpAxis& up, double max_height, const std::vector<char>& joined = {}) {
  double sum = 0.0;
  long count = 0, pairs = 0;
  for (int j : joints) {
    for (int f = 1; f < m.frames(); ++f) {
      if (!joined.empty() && joined[static_cast<size_t>(f)] == 0) continue;
      ++pairs;
      const Eigen::Vector3d a = at(fk, f - 1, j), b = at(fk, f, j);
      if (up_value(a, up) > max_height || up_value(b, up) > max_height) continue;
      sum += ground(b - a, up).norm() * m.fps;
      ++count;
    }
  }
  Skate s;
  if (count > 0) s.speed = sum / static_cast<double>(count);
  if (pairs > 0) s.share = static_cast<double>(count) / static_cast<double>(pairs);
  return s;
}

}  // namespace

SeamCarry seam_carry(const Motion& m, const Eigen::MatrixXd& fk, const UpAxis& up) {
  SeamCarry c;
  const int nf = m.frames();
  if (nf < 3 || m.joints() == 0) return c;
  const FeatureLayout layout = feature_layout(m, up);
  const bool turns = m.skeleton.joints[0].has_rotation();
  auto psi = [&](int f) {
    return turns ? heading_of(m.rotation(f, 0), up, layout.forward_axis) : 0.0;
  };
  auto yaw = [&](double a) { return Eigen::AngleAxisd(a, up.vector()).toRotationMatrix(); };
  const double last_turn = std::remainder(psi(nf - 1) - psi(nf - 2), 2.0 * std::numbers::pi);
  const Eigen::Vector3d last_step = ground(at(fk, nf - 1, 0) - at(fk, nf - 2, 0), up);
  c.next_root = ground(at(fk, nf - 1, 0), up) + yaw(last_turn) * last_step;
  c.turn = yaw(std::remainder(psi(nf - 1) + last_turn - psi(0), 2.0 * std::numbers::pi));
  c.first_root = ground(at(fk, 0, 0), up);
  return c;
}

PhysicalQuality physical_quality(const Motion& output, const Motion& original, const Feet& feet,
                                 const UpAxis& up, bool loop, const std::vector<int>& clip_first) {
  if (output.joints() != original.joints()) {
    throw std::invalid_argument("physical_quality: the output has " +
                                std::to_string(output.joints()) + " joints, the original " +
                                std::to_string(original.joints()));
  }
  PhysicalQuality q;
  const int nf = output.frames();
  const int nf0 = original.frames();
  if (nf == 0 || nf0 == 0 || original.joints() == 0) return q;
  const double extent = original.skeleton.rest_extent();
  const Eigen::MatrixXd fk = forward_kinematics(output);
  const Eigen::MatrixXd fk0 = forward_kinematics(original);
  const bool seam = loop && nf > 1;
  // joined[f]: original frames f - 1 and f are one clip's consecutive frames (empty: all are).
  std::vector<char> joined;
  if (clip_first.size() > 1) {
    joined.assign(static_cast<size_t>(nf0), 1);
    for (const int f : clip_first) {
      if (f > 0 && f < nf0) joined[static_cast<size_t>(f)] = 0;
    }
  }
  auto step_of_original = [&](int f) { return joined.empty() || joined[static_cast<size_t>(f)]; };

  // Pops.
  const double pop_limit = 1.5 * largest_mean_step(fk0, clip_first) + 1e-9 * extent;
  for (int f = 1; f < nf; ++f) {
    if (mean_joint_step(fk, f - 1, f) > pop_limit) ++q.pops;
  }
  // The seam of a loop: frame 0 carried on from the last (seam_carry).
  const SeamCarry carry = seam && nf >= 3 ? seam_carry(output, fk, up) : SeamCarry{};
  if (seam && nf >= 3 && mean_joint_step(fk.row(nf - 1), carry.carried(fk.row(0))) > pop_limit)
    ++q.pops;

  // Flips.
  const std::vector<Eigen::Vector3d> h = headings(output, fk, feet, up);
  const std::vector<Eigen::Vector3d> h0 = headings(original, fk0, feet, up);
  for (size_t f = 1; f < h0.size(); ++f) {
    if (!step_of_original(static_cast<int>(f))) continue;
    q.original_largest_turn_degrees =
        std::max(q.original_largest_turn_degrees, turn_degrees(h0[f - 1], h0[f]));
  }
  const double flip_limit = std::max(45.0, 1.5 * q.original_largest_turn_degrees);
  auto count_turn = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const double t = turn_degrees(a, b);
    q.largest_turn_degrees = std::max(q.largest_turn_degrees, t);
    if (t > flip_limit) ++q.flips;
  };
  for (size_t f = 1; f < h.size(); ++f) count_turn(h[f - 1], h[f]);
  if (seam && nf >= 3) count_turn(h.back(), carry.turn * h.front());

  // Heights.
  std::vector<double> root, lowest, root0, lowest0;
  heights(output, fk, up, root, lowest);
  heights(original, fk0, up, root0, lowest0);
  const auto [root_lo, root_hi] = std::minmax_element(root0.begin(), root0.end());
  const auto [low_lo, low_hi] = std::minmax_element(lowest0.begin(), lowest0.end());
  q.root_height_outside = outside(root, *root_lo, *root_hi) / extent;
  q.lowest_height_outside = outside(lowest, *low_lo, *low_hi) / extent;

  // Foot skate.
  const std::vector<int> contacts = feet.contact_joints();
  for (int j : contacts) {
    if (j < 0 || j >= original.joints()) {
      throw std::invalid_argument("physical_quality: contact joint " + std::to_string(j) +
                                  " is not in the skeleton");
    }
  }
  if (!contacts.empty()) {
    const double max_height = floor_height(fk0, feet, up) + kContactBand * extent;
    const Skate out = foot_skate(output, fk, contacts, up, max_height);
    const Skate orig = foot_skate(original, fk0, contacts, up, max_height, joined);
    q.foot_skate = out.speed / extent;
    q.original_foot_skate = orig.speed / extent;
    q.contact_share = out.share;
    q.original_contact_share = orig.share;
  }
  if (q.original_foot_skate > 0.0) {
    q.foot_skate_ratio = q.foot_skate / q.original_foot_skate;
  } else {
    q.foot_skate_ratio = q.foot_skate > 0.0 ? 1e9 : 1.0;
  }
  return q;
}

}  // namespace mamm::motion
