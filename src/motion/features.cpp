#include "mamm/motion/features.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "angle.hpp"
#include "mamm/motion/rotation.hpp"
#include "parallel/workers.hpp"

namespace mamm::motion {
namespace {

Eigen::Quaterniond yaw(double psi, const UpAxis& up) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(psi, up.vector()));
}

}  // namespace

double heading_of(const Eigen::Quaterniond& q, const UpAxis& up, int forward_axis,
                  double fallback) {
  const Eigen::Vector3d u = up.vector();
  const Eigen::Vector3d f = q * Eigen::Vector3d::Unit(forward_axis);
  const Eigen::Vector3d e0 = Eigen::Vector3d::Unit((up.axis + 1) % 3);
  const Eigen::Vector3d e1 = u.cross(e0);
  const double x = f.dot(e0), y = f.dot(e1);
  if (x * x + y * y < 0.09) return fallback;  // |projection| < 0.3: within ~17 degrees of vertical
  return std::atan2(y, x);
}

FeatureLayout feature_layout(const Motion& motion, std::optional<UpAxis> up) {
  FeatureLayout layout;
  for (int j = 0; j < motion.joints(); ++j) {
    if (motion.skeleton.joints[j].has_rotation()) layout.rotation_joints.push_back(j);
  }
  // GenMM's scale: root displacements commensurate with rotation-matrix entries.
  const double m = std::ceil(motion.skeleton.max_offset_length());
  layout.position_scale = m > 0.0 ? 1.0 / m : 1.0;
  layout.up = up ? *up : (motion.frames() > 0 ? guess_up_axis(motion) : UpAxis{});
  if (motion.frames() > 0 && motion.skeleton.joints[0].has_rotation()) {
    // The root's local axis least aligned with up, on average over the clip.
    double best = 2.0;
    for (int a = 0; a < 3; ++a) {
      double mean = 0.0;
      for (int f = 0; f < motion.frames(); ++f)
        mean +=
            std::abs((motion.rotation(f, 0) * Eigen::Vector3d::Unit(a)).dot(layout.up.vector()));
      mean /= motion.frames();
      if (mean < best - 1e-12) {
        best = mean;
        layout.forward_axis = a;
      }
    }
  }
  if (motion.frames() > 0) {
    layout.start_position = motion.translation(0, 0);
    layout.start_heading = heading_of(motion.rotation(0, 0), layout.up, layout.forward_axis);
  }
  return layout;
}

Eigen::MatrixXd encode(const Motion& motion, const FeatureLayout& layout) {
  const int nf = motion.frames();
  const Eigen::Vector3d u = layout.up.vector();
  const auto [ga, gb] = layout.ground_axes();
  const double s = layout.position_scale;
  const bool root_rotates = !layout.rotation_joints.empty() && layout.rotation_joints[0] == 0;
  Eigen::MatrixXd x(nf, layout.channels());
  std::vector<double> psi(static_cast<size_t>(nf), 0.0);
  for (int f = 0; f < nf; ++f) {
    const double previous = f > 0 ? psi[static_cast<size_t>(f - 1)] : layout.start_heading;
    if (root_rotates)
      psi[static_cast<size_t>(f)] =
          heading_of(motion.rotation(f, 0), layout.up, layout.forward_axis, previous);
  }
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d root = motion.translation(f, 0);
    x(f, 0) = s * root.dot(u);
    if (f > 0) {
      const Eigen::Vector3d d = yaw(psi[static_cast<size_t>(f - 1)], layout.up).conjugate() *
                                (root - motion.translation(f - 1, 0));
      x(f, 1) = s * d[ga];
      x(f, 2) = s * d[gb];
      x(f, 3) = layout.heading_weight *
                wrap_angle(psi[static_cast<size_t>(f)] - psi[static_cast<size_t>(f - 1)]);
    }
    for (size_t r = 0; r < layout.rotation_joints.size(); ++r) {
      const int j = layout.rotation_joints[r];
      Eigen::Quaterniond q = motion.rotation(f, j);
      if (j == 0) q = yaw(psi[static_cast<size_t>(f)], layout.up).conjugate() * q;  // the tilt P_t
      const Eigen::Matrix3d m = q.toRotationMatrix();
      for (int a = 0; a < 3; ++a)
        x.block<1, 3>(f, FeatureLayout::block(static_cast<int>(r)) + 3 * a) = m.row(a);
    }
  }
  if (nf > 1) {
    x.block<1, 3>(0, 1) = x.block<1, 3>(1, 1);
  } else if (nf == 1) {
    x.block<1, 3>(0, 1).setZero();
  }
  return x;
}

Motion decode(const Eigen::MatrixXd& features, const FeatureLayout& layout, const Motion& like,
              DecodeReport* report, int threads) {
  if (features.cols() != layout.channels()) {
    throw std::invalid_argument("decode: feature matrix has " + std::to_string(features.cols()) +
                                " columns, the layout expects " +
                                std::to_string(layout.channels()));
  }
  Motion out;
  out.skeleton = like.skeleton;
  out.fps = like.fps;
  const int nf = static_cast<int>(features.rows());
  out.resize(nf);
  const Eigen::Vector3d u = layout.up.vector();
  const auto [ga, gb] = layout.ground_axes();
  const double s = layout.position_scale;
  // The heading and the root's position, integrated frame by frame.
  std::vector<double> psi(static_cast<size_t>(nf));
  double heading = layout.start_heading;
  Eigen::Vector3d ground = layout.start_position - layout.start_position.dot(u) * u;
  for (int f = 0; f < nf; ++f) {
    if (f > 0) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[ga] = features(f, 1) / s;
      d[gb] = features(f, 2) / s;
      ground += yaw(heading, layout.up) * d;
      heading = wrap_angle(heading + features(f, 3) / layout.heading_weight);
    }
    psi[static_cast<size_t>(f)] = heading;
    out.translations.block<1, 3>(f, 0) = (ground + (features(f, 0) / s) * u).transpose();
  }
  // The rotations, chunk by chunk: each chunk's blend check, then the first worst in frame order.
  constexpr int kChunk = 64;
  const int chunks = (nf + kChunk - 1) / kChunk;
  std::vector<DecodeReport> part(static_cast<size_t>(chunks));
  auto fit = [&](int chunk, int /*thread*/) {
    DecodeReport& rep = part[static_cast<size_t>(chunk)];
    for (int f = chunk * kChunk; f < std::min(nf, (chunk + 1) * kChunk); ++f) {
      for (size_t r = 0; r < layout.rotation_joints.size(); ++r) {
        const int j = layout.rotation_joints[r];
        Eigen::Matrix3d m;
        for (int a = 0; a < 3; ++a)
          m.row(a) = features.block<1, 3>(f, FeatureLayout::block(static_cast<int>(r)) + 3 * a);
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
        eig.computeDirect(m.transpose() * m, Eigen::EigenvaluesOnly);
        const double smallest =
            std::clamp(std::sqrt(std::max(eig.eigenvalues()[0], 0.0)), 0.0, 1.0);  // σ_min
        const double spread = 2.0 * std::acos(smallest) * 180.0 / std::numbers::pi;
        if (rep.worst_frame < 0 || spread > rep.worst_blend_degrees) {
          rep.worst_blend_degrees = spread;
          rep.worst_frame = f;
          rep.worst_joint = j;
        }
        Eigen::Quaterniond q(nearest_rotation(m));
        if (j == 0) q = yaw(psi[static_cast<size_t>(f)], layout.up) * q;
        out.rotation(f, j) = q.normalized();
      }
    }
  };
  if (threads > 1 && chunks > 1) {
    parallel::Lease lease(std::min(threads, chunks));
    lease.workers().run(chunks, fit);
  } else {
    for (int c = 0; c < chunks; ++c) fit(c, 0);
  }
  DecodeReport rep;
  for (const DecodeReport& p : part) {
    if (p.worst_frame >= 0 &&
        (rep.worst_frame < 0 || p.worst_blend_degrees > rep.worst_blend_degrees))
      rep = p;
  }
  if (report != nullptr) *report = rep;
  return out;
}

}  // namespace mamm::motion
