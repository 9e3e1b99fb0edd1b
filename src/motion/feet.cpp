#include "mamm/motion/feet.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>

#include "mamm/motion/forward_kinematics.hpp"

namespace mamm::motion {

std::vector<int> Feet::contact_joints() const {
  std::vector<int> out;
  for (const Leg& leg : legs) {
    if (leg.ankle >= 0) out.push_back(leg.ankle);
    if (leg.toe >= 0) out.push_back(leg.toe);
  }
  return out;
}

namespace {

enum class Side { none, left, right };
enum class Role { none, hip, knee, ankle, toe };

// Lower-case words of a joint name: split at separators (_ . : - space), at lower-to-upper case
// changes ("lThigh" -> l, thigh) and before the last capital of a capital run followed by a
// lower-case letter ("LHipJoint" -> l, hip, joint). A namespace prefix ("mixamorig:") is dropped.
std::vector<std::string> words(std::string name) {
  const size_t colon = name.rfind(':');
  if (colon != std::string::npos) name = name.substr(colon + 1);
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    if (!cur.empty()) out.push_back(cur);
    cur.clear();
  };
  for (size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) {
      flush();
      continue;
    }
    if (std::isupper(c) && !cur.empty()) {
      const unsigned char prev = static_cast<unsigned char>(name[i - 1]);
      const bool next_lower =
          i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1]));
      if (std::islower(prev) || std::isdigit(prev) || (std::isupper(prev) && next_lower)) flush();
    }
    cur.push_back(static_cast<char>(std::tolower(c)));
  }
  flush();
  return out;
}

bool is_helper_word(const std::string& w) {
  static const char* const kHelpers[] = {"twist", "share", "roll",   "helper", "nub", "end",   "ik",
                                         "fk",    "pole",  "target", "mch",    "org", "offset"};
  for (const char* h : kHelpers) {
    if (w.rfind(h, 0) == 0) return true;
  }
  return false;
}

// The side and the role of one joint name, from its words; Role::none for helper bones (twist,
// share, roll, IK targets) and for every other joint.
struct NameInfo {
  Side side = Side::none;
  Role role = Role::none;
};

NameInfo classify(const std::string& name) {
  std::vector<std::string> w = words(name);
  NameInfo info;
  // "leftupleg" written as one word: split the side off.
  if (w.size() == 1) {
    for (const char* s : {"left", "right"}) {
      const std::string p = s;
      if (w[0].size() > p.size() && w[0].rfind(p, 0) == 0) {
        w = {p, w[0].substr(p.size())};
        break;
      }
    }
  }
  int side_at = -1;
  for (size_t i = 0; i < w.size(); ++i) {
    const std::string& x = w[i];
    if (x == "l" || x == "left" || x == "lt") info.side = Side::left;
    if (x == "r" || x == "right" || x == "rt") info.side = Side::right;
    if (info.side != Side::none) {
      side_at = static_cast<int>(i);
      break;
    }
  }
  if (info.side == Side::none) return info;
  // The role words: those after the side word ("CC_Base_L_Thigh", "Bip01 L Calf"), or those
  // before it when it ends the name ("thigh.L").
  std::vector<std::string> role_words;
  if (side_at + 1 < static_cast<int>(w.size())) {
    role_words.assign(w.begin() + side_at + 1, w.end());
  } else {
    role_words.assign(w.begin(), w.begin() + side_at);
    if (!role_words.empty() && (role_words.front() == "def" || role_words.front() == "cc"))
      role_words.erase(role_words.begin());
  }
  std::string role;
  for (const std::string& x : role_words) {
    if (is_helper_word(x)) return info;
    role += x;
  }
  while (!role.empty() && std::isdigit(static_cast<unsigned char>(role.back()))) role.pop_back();
  static const std::pair<const char*, Role> kRoles[] = {
      {"upleg", Role::hip},       {"upperleg", Role::hip},  {"thigh", Role::hip},
      {"hip", Role::hip},         {"femur", Role::hip},     {"legupper", Role::hip},
      {"leg", Role::knee},        {"lowerleg", Role::knee}, {"loleg", Role::knee},
      {"calf", Role::knee},       {"shin", Role::knee},     {"knee", Role::knee},
      {"tibia", Role::knee},      {"leglower", Role::knee}, {"foot", Role::ankle},
      {"ankle", Role::ankle},     {"toe", Role::toe},       {"toes", Role::toe},
      {"toebase", Role::toe},     {"ball", Role::toe},      {"football", Role::toe},
      {"toebasejoint", Role::toe}};
  for (const auto& [key, r] : kRoles) {
    if (role == key) info.role = r;
  }
  return info;
}

bool is_ancestor(const Skeleton& s, int ancestor, int j) {
  for (int p = s.joints[j].parent; p >= 0; p = s.joints[p].parent) {
    if (p == ancestor) return true;
  }
  return false;
}

int depth(const Skeleton& s, int j) {
  int d = 0;
  for (int p = s.joints[j].parent; p >= 0; p = s.joints[p].parent) ++d;
  return d;
}

// The skeleton family a leg's joint names come from, for Feet::how.
std::string family(const Skeleton& s, const Leg& leg) {
  const std::string& hip = s.joints[leg.hip].name;
  if (hip.find("CC_Base_") != std::string::npos) return "Character Creator";
  if (hip.find("mixamorig") != std::string::npos) return "Mixamo";
  if (hip.find("UpLeg") != std::string::npos) return "CMU/cgspeed";
  if (hip.find("Bip") == 0) return "3ds Max Biped";
  if (hip.size() > 1 && (hip[0] == 'l' || hip[0] == 'r') && hip.substr(1) == "Thigh")
    return "SecondLife/Poser";
  if (hip.find(".L") != std::string::npos || hip.find(".R") != std::string::npos) return "Blender";
  std::string out = hip + "/" + s.joints[leg.knee].name + "/" + s.joints[leg.ankle].name;
  if (leg.toe >= 0) out += "/" + s.joints[leg.toe].name;
  return out;
}

// One leg per side from joint names: the hip, knee, ankle (each a descendant of the one before)
// whose chain is the shortest, and the nearest named toe below the ankle.
std::optional<Leg> named_leg(const Skeleton& s, const std::vector<NameInfo>& info, Side side) {
  std::optional<Leg> best;
  int best_span = std::numeric_limits<int>::max();
  const int n = s.size();
  for (int h = 0; h < n; ++h) {
    if (info[h].side != side || info[h].role != Role::hip) continue;
    for (int k = 0; k < n; ++k) {
      if (info[k].side != side || info[k].role != Role::knee || !is_ancestor(s, h, k)) continue;
      for (int a = 0; a < n; ++a) {
        if (info[a].side != side || info[a].role != Role::ankle || !is_ancestor(s, k, a)) continue;
        const int span = depth(s, a) - depth(s, h);
        if (span < best_span) {
          best_span = span;
          best = Leg{side == Side::left ? "left" : "right", h, k, a, -1};
        }
      }
    }
  }
  if (!best) return best;
  int toe_depth = std::numeric_limits<int>::max();
  for (int t = 0; t < n; ++t) {
    if (info[t].side != side || info[t].role != Role::toe || !is_ancestor(s, best->ankle, t))
      continue;
    if (depth(s, t) < toe_depth) {
      toe_depth = depth(s, t);
      best->toe = t;
    }
  }
  return best;
}

// Legs by topology: at the first joint with two or more child chains that reach well below it in
// the rest pose, the two that reach lowest; in each, the path down to its lowest joint with
// coincident joints (zero-length twist bones) merged, and the two consecutive bones of largest
// summed length taken as thigh and shin.
std::vector<Leg> topology_legs(const Skeleton& s, const UpAxis& up) {
  const int n = s.size();
  std::vector<Eigen::Vector3d> pos(static_cast<size_t>(n));
  std::vector<std::vector<int>> children(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    const Joint& joint = s.joints[j];
    pos[j] = joint.parent < 0 ? Eigen::Vector3d(joint.offset)
                              : Eigen::Vector3d(pos[joint.parent] + joint.offset);
    if (joint.parent >= 0) children[joint.parent].push_back(j);
  }
  const Eigen::Vector3d u = up.vector();
  const double extent = s.rest_extent();
  // Lowest joint (by height) in each subtree, children before parents in reverse file order.
  std::vector<int> lowest(static_cast<size_t>(n));
  for (int j = n - 1; j >= 0; --j) {
    lowest[j] = j;
    for (int c : children[j]) {
      if (pos[lowest[c]].dot(u) < pos[lowest[j]].dot(u)) lowest[j] = lowest[c];
    }
  }
  for (int b = 0; b < n; ++b) {
    std::vector<int> down;
    for (int c : children[b]) {
      if (pos[b].dot(u) - pos[lowest[c]].dot(u) > 0.25 * extent) down.push_back(c);
    }
    if (down.size() < 2) continue;
    std::sort(down.begin(), down.end(),
              [&](int x, int y) { return pos[lowest[x]].dot(u) < pos[lowest[y]].dot(u); });
    down.resize(2);
    std::sort(down.begin(), down.end());
    std::vector<Leg> legs;
    for (int c : down) {
      std::vector<int> path;
      for (int j = lowest[c]; j != b; j = s.joints[j].parent) path.push_back(j);
      std::reverse(path.begin(), path.end());
      std::vector<int> merged;
      for (int j : path) {
        if (!merged.empty() && (pos[j] - pos[merged.back()]).norm() < 1e-3 * extent) continue;
        merged.push_back(j);
      }
      if (merged.size() < 3) continue;
      size_t at = 0;
      double longest = -1.0;
      for (size_t i = 0; i + 2 < merged.size(); ++i) {
        const double len = (pos[merged[i + 1]] - pos[merged[i]]).norm() +
                           (pos[merged[i + 2]] - pos[merged[i + 1]]).norm();
        if (len > longest + 1e-9 * extent) {
          longest = len;
          at = i;
        }
      }
      Leg leg;
      leg.hip = merged[at];
      leg.knee = merged[at + 1];
      leg.ankle = merged[at + 2];
      leg.toe = at + 3 < merged.size() ? merged[at + 3] : -1;
      leg.side = "leg " + std::to_string(legs.size() + 1);
      // The names may still say the side where they say nothing of the role.
      for (int j : {leg.hip, leg.knee, leg.ankle}) {
        const Side side = classify(s.joints[j].name).side;
        if (side != Side::none) {
          leg.side = side == Side::left ? "left" : "right";
          break;
        }
      }
      legs.push_back(leg);
    }
    if (legs.size() == 2 && legs[0].side != legs[1].side) {
      if (legs[0].side == "right" && legs[1].side == "left") std::swap(legs[0], legs[1]);
      return legs;
    }
  }
  return {};
}

}  // namespace

Feet find_feet(const Skeleton& skeleton, const UpAxis& up) {
  Feet feet;
  if (skeleton.size() == 0) {
    feet.how = "no legs: the skeleton has no joints";
    return feet;
  }
  std::vector<NameInfo> info;
  info.reserve(skeleton.joints.size());
  for (const Joint& j : skeleton.joints) info.push_back(classify(j.name));
  std::vector<Leg> named;
  for (Side side : {Side::left, Side::right}) {
    if (auto leg = named_leg(skeleton, info, side)) named.push_back(*leg);
  }
  if (named.size() == 2) {
    feet.legs = named;
    feet.how = "names (" + family(skeleton, named[0]) + ")";
    return feet;
  }
  feet.legs = topology_legs(skeleton, up);
  if (feet.found()) {
    feet.how = named.empty() ? "topology" : "topology (names gave one leg)";
    return feet;
  }
  if (!named.empty()) {
    feet.legs = named;
    feet.how = "names (" + family(skeleton, named[0]) + "), one leg only";
    return feet;
  }
  feet.how =
      "no legs: no joint names of a left and right hip, knee and ankle, and no two chains of three "
      "or more joints leave a joint downwards in the rest pose";
  return feet;
}

namespace {

/// The q-quantile of `h` (not empty; sorted here), linearly interpolated.
double percentile(std::vector<double>& h, double q) {
  std::sort(h.begin(), h.end());
  const double at = q * static_cast<double>(h.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(at));
  const size_t hi = std::min(lo + 1, h.size() - 1);
  return h[lo] + (at - static_cast<double>(lo)) * (h[hi] - h[lo]);
}

double height(const Eigen::MatrixXd& fk, int f, int j, const UpAxis& up) {
  const double v = fk(f, 3 * j + up.axis);
  return up.positive ? v : -v;
}

}  // namespace

/// detect_contacts' fallback for a leg with fewer than kMinContactFrames still frames in the band:
/// each joint's still frames up to kStanceBand skeleton heights above the floor give its stance
/// height (their 10th percentile), and the band is taken above that instead. bench_clean_motion
/// (600 alignments): 550 -> 560 clean on the default schedule, 533 -> 547 on --quick, none made
/// worse (only the run 002_03 and its 30 fps copy change). Tried and not kept: the stance height
/// for every joint of every clip (--quick 560 clean, but 6 clean outputs lost: ankles now planted
/// at their stance height with the toes sweeping the floor round them as the ankle lock let go).
constexpr double kStanceBand = 0.1;
constexpr int kMinContactFrames = 3;

double floor_height(const Eigen::MatrixXd& fk, const Feet& feet, const UpAxis& up) {
  std::vector<int> joints = feet.contact_joints();
  if (joints.empty()) {
    for (int j = 0; j < fk.cols() / 3; ++j) joints.push_back(j);
  }
  std::vector<double> h;
  h.reserve(static_cast<size_t>(fk.rows()) * joints.size());
  for (int f = 0; f < fk.rows(); ++f) {
    for (int j : joints) h.push_back(height(fk, f, j, up));
  }
  if (h.empty()) return 0.0;
  return percentile(h, 0.02);
}

Eigen::MatrixXd detect_contacts(const Motion& motion, const Eigen::MatrixXd& fk, const Feet& feet,
                                const UpAxis& up, double floor, double height_tolerance,
                                double speed_tolerance) {
  const std::vector<int> joints = feet.contact_joints();
  const int nf = static_cast<int>(fk.rows());
  const int nc = static_cast<int>(joints.size());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(nf, nc);
  const double extent = motion.skeleton.rest_extent();
  const double max_speed = speed_tolerance * extent;
  // Column c's frames that are still and no higher than `top`.
  auto mark = [&](int c, const std::vector<double>& speed, double top) {
    const int j = joints[static_cast<size_t>(c)];
    int n = 0;
    for (int f = 0; f < nf; ++f) {
      if (height(fk, f, j, up) > top || speed[static_cast<size_t>(f)] >= max_speed) continue;
      out(f, c) = 1.0;
      ++n;
    }
    return n;
  };
  int c = 0;
  for (const Leg& leg : feet.legs) {
    const int first = c, count = (leg.ankle >= 0 ? 1 : 0) + (leg.toe >= 0 ? 1 : 0);
    std::vector<std::vector<double>> speeds;
    int found = 0;
    for (int k = 0; k < count; ++k) {
      speeds.push_back(ground_speeds(fk, joints[static_cast<size_t>(first + k)], up, motion.fps));
      found += mark(first + k, speeds.back(), floor + height_tolerance * extent);
    }
    // A leg that is never still within the band (a retargeted clip whose planted feet stand
    // above the floor its toes dip to in the swing): its joints' own stance heights instead.
    if (found < kMinContactFrames) {
      for (int k = 0; k < count; ++k) {
        const int j = joints[static_cast<size_t>(first + k)];
        std::vector<double> still;
        for (int f = 0; f < nf; ++f) {
          const double h = height(fk, f, j, up);
          if (speeds[static_cast<size_t>(k)][static_cast<size_t>(f)] < max_speed &&
              h <= floor + kStanceBand * extent)
            still.push_back(h);
        }
        if (static_cast<int>(still.size()) < kMinContactFrames) continue;
        mark(first + k, speeds[static_cast<size_t>(k)],
             percentile(still, 0.1) + height_tolerance * extent);
      }
    }
    c += count;
  }
  return out;
}

double SwingClearance::at(double speed) const {
  double h = 0.0;
  for (size_t i = 0; i < min_speed.size() && speed >= min_speed[i]; ++i) h = height[i];
  return h;
}

std::vector<double> ground_speeds(const Eigen::MatrixXd& fk, int j, const UpAxis& up, double fps,
                                  bool loop) {
  const int nf = static_cast<int>(fk.rows());
  std::vector<double> v(static_cast<size_t>(std::max(nf, 0)), 0.0);
  if (nf < 2) return v;
  for (int f = 0; f < nf; ++f) {
    int a = f - 1, b = f + 1;
    if (loop && nf > 2) {
      a = (a + nf) % nf, b = b % nf;
    } else {
      a = std::max(a, 0), b = std::min(b, nf - 1);
    }
    const int span = loop && nf > 2 ? 2 : b - a;
    Eigen::Vector3d d = (fk.block<1, 3>(b, 3 * j) - fk.block<1, 3>(a, 3 * j)).transpose();
    d[up.axis] = 0.0;
    v[static_cast<size_t>(f)] = d.norm() * fps / static_cast<double>(span);
  }
  return v;
}

/// The quantile of a speed bin's heights that SwingClearance keeps. 0.1: below it a moving foot
/// passes lower than nine in ten of the original's frames at that speed. Measured on
/// bench_clean_motion --quick with the root carried (RootCarrier), 600 alignments (the sweep took
/// the sample below the quantile, not interpolated): at 0.02 (the clip's lowest, the first
/// choice) 296 clean, the median output/original contact share 1.09 (the blended feet dragged
/// along the floor), 83 below 0.8; at 0.05: 335, 1.08, 92; at 0.1: 368, 1.05, 108; at 0.15: 402,
/// 1.04, 118, and 4 more outputs whose lowest joint left the original's height range; at 0.2:
/// 406, 1.02, 121, 9 more. 0.1 keeps the height range and halves the distance to the original's
/// contact share (interpolated, as here: 378 clean, 1.05, 110).
constexpr double kSwingQuantile = 0.1;

/// From this speed on (skeleton heights per second, a bin edge: 4x detect_contacts' speed
/// tolerance) a foot is swinging, and SwingClearance keeps it at least kSwingAboveBand skeleton
/// heights above the floor, just above ALGORITHM.md §7's 3 % contact band, whatever the quantile.
/// A clip whose own fast toes pass low (the Character Creator kicks and dances 005_07 and 005_12:
/// its 10th percentile inside the band) had its blends' lift-offs and landings sweep along the
/// floor at 2-3.5 skeleton heights a second, and their outputs spend fewer frames planted than the
/// original, so those frames weigh more in the output's skate. bench_clean_motion (with the glides
/// planted): default schedule 584 -> 592 clean of 600 from 0.6 (590 from 1.2, 585 from 2.4),
/// --quick 572 -> 581 (577 from 1.2), none made worse; the outputs whose feet are on the floor less
/// than 0.8x as often as the original's 105 -> 116 (108 from 1.2).
constexpr double kSwingAboveBandFrom = 0.6;
constexpr double kSwingAboveBand = 0.031;

std::vector<int> foot_joints(const Skeleton& skeleton, const Leg& leg) {
  std::vector<int> out;
  const int nj = static_cast<int>(skeleton.joints.size());
  if (leg.ankle < 0 || leg.ankle >= nj) return out;
  std::vector<char> below(static_cast<size_t>(nj), 0);
  for (int j = 0; j < nj; ++j) {
    const int p = skeleton.joints[static_cast<size_t>(j)].parent;
    below[static_cast<size_t>(j)] = j == leg.ankle || (p >= 0 && below[static_cast<size_t>(p)]);
    if (below[static_cast<size_t>(j)]) out.push_back(j);
  }
  return out;
}

double lowest_point(const Motion& motion, const Eigen::MatrixXd& fk, int f,
                    const std::vector<int>& joints, const UpAxis& up) {
  const Eigen::Vector3d upv = up.vector();
  double lo = std::numeric_limits<double>::infinity();
  for (const int j : joints) {
    const Eigen::Vector3d p = fk.block<1, 3>(f, 3 * j).transpose();
    lo = std::min(lo, p.dot(upv));
    const Joint& joint = motion.skeleton.joints[static_cast<size_t>(j)];
    if (!joint.end_site) continue;
    Eigen::Quaterniond g = motion.rotation(f, j);  // the joint's global rotation
    for (int a = joint.parent; a >= 0; a = motion.skeleton.joints[static_cast<size_t>(a)].parent)
      g = motion.rotation(f, a) * g;
    lo = std::min(lo, (p + g * *joint.end_site).dot(upv));
  }
  return lo;
}

SwingClearance swing_clearance(const Motion& motion, const Eigen::MatrixXd& fk, const Feet& feet,
                               const UpAxis& up, double floor) {
  SwingClearance out;
  out.floor = floor;
  const std::vector<int> joints = feet.contact_joints();
  if (joints.empty() || fk.rows() < 1) return out;
  double ground = std::numeric_limits<double>::infinity();
  std::vector<double> lowest(static_cast<size_t>(fk.rows()),
                             std::numeric_limits<double>::infinity());
  for (const Leg& leg : feet.legs) {
    const std::vector<int> foot = foot_joints(motion.skeleton, leg);
    for (int f = 0; f < fk.rows(); ++f) {
      const double lo = lowest_point(motion, fk, f, foot, up);
      ground = std::min(ground, lo);
      lowest[static_cast<size_t>(f)] = std::min(lowest[static_cast<size_t>(f)], lo);
    }
  }
  if (std::isfinite(ground)) {
    out.ground = ground;
    out.stance_top = *std::max_element(lowest.begin(), lowest.end());
  }
  if (fk.rows() < 2) return out;
  const double extent = motion.skeleton.rest_extent();
  const std::vector<double> edges = {0.15, 0.3, 0.6, 1.2, 2.4};  // skeleton heights per second
  std::vector<std::vector<double>> bins(edges.size());
  for (int j : joints) {
    const std::vector<double> v = ground_speeds(fk, j, up, motion.fps);
    for (int f = 0; f < fk.rows(); ++f) {
      const double s = v[static_cast<size_t>(f)] / extent;
      if (s < edges[0]) continue;
      size_t i = 0;
      while (i + 1 < edges.size() && s >= edges[i + 1]) ++i;
      bins[i].push_back(std::max(0.0, height(fk, f, j, up) - floor));
    }
  }
  for (size_t i = 0; i < edges.size(); ++i) {
    std::vector<double>& h = bins[i];
    if (h.size() < 10) continue;
    out.min_speed.push_back(edges[i] * extent);
    double clearance = percentile(h, kSwingQuantile);
    if (edges[i] >= kSwingAboveBandFrom) clearance = std::max(clearance, kSwingAboveBand * extent);
    out.height.push_back(clearance);
  }
  return out;
}

}  // namespace mamm::motion
