#include "mamm/motion/pose_speed.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cstddef>
#include <vector>

#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/physical_quality.hpp"

namespace mamm::motion {

namespace {

// Global joint positions (1 by 3·#joints, file units) of one pose: local rotations `rot`
// (#joints) and local translations `trans` (1 by 3·#joints, the root's global), as
// forward_kinematics computes them.
void pose_positions(const Skeleton& s, const Eigen::Quaterniond* rot,
                    const Eigen::Ref<const Eigen::RowVectorXd>& trans,
                    std::vector<Eigen::Matrix3d>& global, Eigen::Ref<Eigen::RowVectorXd> out) {
  const int nj = s.size();
  for (int j = 0; j < nj; ++j) {
    const int p = s.joints[static_cast<size_t>(j)].parent;
    const Eigen::Matrix3d local = rot[j].toRotationMatrix();
    const Eigen::Vector3d t = trans.segment<3>(3 * j).transpose();
    if (p < 0) {
      global[static_cast<size_t>(j)] = local;
      out.segment<3>(3 * j) = t.transpose();
    } else {
      global[static_cast<size_t>(j)] = global[static_cast<size_t>(p)] * local;
      out.segment<3>(3 * j) =
          out.segment<3>(3 * p) + (global[static_cast<size_t>(p)] * t).transpose();
    }
  }
}

// One step of the limit. In: the previous output pose (`prev_rot`, its positions `prev_pos`) and
// the blend's pose for this frame (`rot`, `trans`). Out: `rot` and the root's height in `trans`
// (component `up_axis` of its first three) become the output's, and `pos` its positions. A step
// within `limit` keeps the blend's pose; a longer one slerps every joint's rotation from the
// previous pose, and moves the root's height from the previous one, by the largest fraction a in
// [0, 1] whose step is within the limit (bisection, 12 halvings: a to 1/4096). The root's
// ground-plane position and the other joints' translations stay the blend's. When even a = 0
// steps too far, the ground-plane travel alone is too fast and the blend's pose is kept: holding
// the pose would not slow it.
bool limit_step(const Skeleton& s, const Eigen::Quaterniond* prev_rot,
                const Eigen::RowVectorXd& prev_pos, Eigen::Quaterniond* rot,
                Eigen::RowVectorXd& trans, int up_axis, double limit,
                std::vector<Eigen::Matrix3d>& global, Eigen::RowVectorXd& pos,
                std::vector<Eigen::Quaterniond>& scratch) {
  const int nj = s.size();
  pose_positions(s, rot, trans, global, pos);
  if (limit <= 0.0 || mean_joint_step(prev_pos, pos) <= limit) return false;
  scratch.resize(static_cast<size_t>(nj));
  const double height = trans[up_axis], prev_height = prev_pos[up_axis];
  auto at = [&](double a) {
    for (int j = 0; j < nj; ++j) scratch[static_cast<size_t>(j)] = prev_rot[j].slerp(a, rot[j]);
    trans[up_axis] = prev_height + a * (height - prev_height);
    pose_positions(s, scratch.data(), trans, global, pos);
    return mean_joint_step(prev_pos, pos);
  };
  if (at(0.0) > limit) {
    trans[up_axis] = height;
    pose_positions(s, rot, trans, global, pos);
    return false;
  }
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (at(mid) <= limit ? lo : hi) = mid;
  }
  at(lo);
  for (int j = 0; j < nj; ++j) rot[j] = scratch[static_cast<size_t>(j)];
  return true;
}

}  // namespace

double mean_joint_step(const Eigen::Ref<const Eigen::RowVectorXd>& from,
                       const Eigen::Ref<const Eigen::RowVectorXd>& to) {
  const auto nj = from.size() / 3;
  if (nj == 0) return 0.0;
  double sum = 0.0;
  for (Eigen::Index j = 0; j < nj; ++j)
    sum += (to.segment<3>(3 * j) - from.segment<3>(3 * j)).norm();
  return sum / static_cast<double>(nj);
}

double mean_joint_step(const Eigen::MatrixXd& fk, int a, int b) {
  return mean_joint_step(fk.row(a), fk.row(b));
}

double largest_mean_step(const Eigen::MatrixXd& fk, const std::vector<int>& clip_first) {
  std::vector<char> boundary(static_cast<size_t>(fk.rows()), 0);
  for (const int f : clip_first) {
    if (f > 0 && f < fk.rows()) boundary[static_cast<size_t>(f)] = 1;
  }
  double largest = 0.0;
  for (Eigen::Index f = 1; f < fk.rows(); ++f) {
    if (boundary[static_cast<size_t>(f)] == 0)
      largest = std::max(largest, mean_joint_step(fk.row(f - 1), fk.row(f)));
  }
  return largest;
}

PoseSpeedResult limit_pose_speed(const Motion& m, double limit, const UpAxis& up, bool loop) {
  PoseSpeedResult r{m, 0};
  const int nf = m.frames(), nj = m.joints();
  if (limit <= 0.0 || nf < 2 || nj == 0) return r;
  Motion& out = r.motion;
  const Eigen::MatrixXd fk = forward_kinematics(m);
  std::vector<Eigen::Matrix3d> global(static_cast<size_t>(nj));
  std::vector<Eigen::Quaterniond> scratch;
  Eigen::RowVectorXd prev_pos = fk.row(0), pos(3 * nj), trans(3 * nj);
  std::vector<Eigen::Quaterniond> prev_rot(static_cast<size_t>(nj));
  std::vector<char> limited(static_cast<size_t>(nf), 0);
  auto keep = [&](int f) {
    for (int j = 0; j < nj; ++j) prev_rot[static_cast<size_t>(j)] = out.rotation(f, j);
  };

  if (!loop || nf < 3) {
    keep(0);
    for (int f = 1; f < nf; ++f) {
      trans = m.translations.row(f);
      limited[static_cast<size_t>(f)] =
          limit_step(m.skeleton, prev_rot.data(), prev_pos, &out.rotation(f, 0), trans, up.axis,
                     limit, global, pos, scratch);
      out.translations.row(f) = trans;
      prev_pos = pos;
      keep(f);
    }
  } else {
    // A loop: start after the calmest step of the blend (frame s passes unchanged) and go round,
    // through the seam, until a frame comes out as it did the lap before (from there on every
    // frame would repeat), at most two laps.
    const SeamCarry carry = seam_carry(m, fk, up);
    const Eigen::RowVectorXd carried_fk0 = carry.carried(fk.row(0));
    auto blend_step = [&](int f) {  // the blend's step into frame f
      return f == 0 ? mean_joint_step(fk.row(nf - 1), carried_fk0)
                    : mean_joint_step(fk.row(f - 1), fk.row(f));
    };
    int s = 0;
    for (int f = 1; f < nf; ++f) {
      if (blend_step(f) < blend_step(s)) s = f;
    }
    const Eigen::Quaterniond turn(carry.turn);
    keep(s);
    prev_pos = fk.row(s);
    std::vector<Eigen::Quaterniond> before(static_cast<size_t>(nj));
    for (int k = 1; k <= 2 * nf; ++k) {
      const int f = (s + k) % nf;
      Eigen::Quaterniond* rot = &out.rotation(f, 0);
      std::copy(rot, rot + nj, before.begin());
      const double height_before = out.translations(f, up.axis);
      // the blend's pose for this frame (frame 0 carried on past the last frame)
      for (int j = 0; j < nj; ++j) rot[j] = m.rotation(f, j);
      trans = m.translations.row(f);
      if (f == 0) {
        rot[0] = turn * rot[0];
        trans.segment<3>(0) = carry(m.translation(0, 0)).transpose();  // the same height
      }
      const bool lim = limit_step(m.skeleton, prev_rot.data(), prev_pos, rot, trans, up.axis, limit,
                                  global, pos, scratch);
      out.translations(f, up.axis) = trans[up.axis];
      prev_pos = pos;
      if (f == 0) {  // back into frame 0's own place, for the step into frame 1
        rot[0] = turn.conjugate() * rot[0];
        pose_positions(m.skeleton, rot, out.translations.row(0), global, prev_pos);
      }
      keep(f);
      bool same = k >= nf && height_before == out.translations(f, up.axis);
      for (int j = 0; same && j < nj; ++j)
        same = before[static_cast<size_t>(j)].coeffs() == rot[j].coeffs();
      limited[static_cast<size_t>(f)] = lim;
      if (same) break;
    }
  }
  r.limited_frames = static_cast<int>(std::count(limited.begin(), limited.end(), 1));
  return r;
}

bool PoseSpeedLimiter::next(Motion& m, int f) {
  const int nj = m.joints();
  global_.resize(static_cast<size_t>(nj));
  pos_.resize(3 * nj);
  Eigen::RowVectorXd trans = m.translations.row(f);
  bool limited = false;
  if (!have_) {
    pose_positions(m.skeleton, &m.rotation(f, 0), trans, global_, pos_);
  } else {
    limited = limit_step(m.skeleton, rotations_.data(), positions_, &m.rotation(f, 0), trans,
                         up_.axis, limit_, global_, pos_, scratch_);
    m.translations.row(f) = trans;
  }
  rotations_.assign(&m.rotation(f, 0), &m.rotation(f, 0) + nj);
  positions_.swap(pos_);
  have_ = true;
  return limited;
}

}  // namespace mamm::motion
