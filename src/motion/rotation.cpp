#include "mamm/motion/rotation.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace mamm::motion {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Vector3d unit_axis(int axis) { return Eigen::Vector3d::Unit(axis); }

// Angle in radians shifted by a multiple of 2π to lie nearest to `ref`.
double nearest_turn(double angle, double ref) {
  const double two_pi = 2.0 * std::numbers::pi;
  return angle + two_pi * std::round((ref - angle) / two_pi);
}

}  // namespace

Eigen::Quaterniond euler_to_quaternion(std::span<const int> axes, std::span<const double> degrees) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const size_t n = std::min(axes.size(), degrees.size());
  for (size_t i = 0; i < n; ++i) {
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(degrees[i] * kDeg, unit_axis(axes[i])));
  }
  return q.normalized();
}

Eigen::Vector3d quaternion_to_euler(const Eigen::Quaterniond& q, const std::array<int, 3>& axes,
                                    const Eigen::Vector3d& previous) {
  // R = R_i(a) R_j(b) R_k(c) for distinct axes (i, j, k); sigma = +1 for a cyclic order (XYZ, YZX,
  // ZXY), -1 otherwise. Then R[i][k] = sigma·sin b, a = atan2(-sigma R[j][k], R[k][k]) and
  // c = atan2(-sigma R[i][j], R[i][i]). The second solution is (a + π, π − b, c + π).
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const int i = axes[0], j = axes[1], k = axes[2];
  const double sigma = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sb = std::clamp(sigma * r(i, k), -1.0, 1.0);
  const double b = std::asin(sb);
  const Eigen::Vector3d prev = previous * kDeg;
  double a = 0.0;
  double c = 0.0;
  if (std::sqrt(std::max(0.0, 1.0 - sb * sb)) > 1e-9) {
    a = std::atan2(-sigma * r(j, k), r(k, k));
    c = std::atan2(-sigma * r(i, j), r(i, i));
  } else {
    // Gimbal lock: only a ± c is determined. Keep c from the previous frame, solve a from
    // R_i(a) = R · R_k(c)^T · R_j(b)^T.
    c = prev[2];
    const Eigen::Matrix3d m = r *
                              Eigen::AngleAxisd(c, unit_axis(k)).toRotationMatrix().transpose() *
                              Eigen::AngleAxisd(b, unit_axis(j)).toRotationMatrix().transpose();
    const int u = (i + 1) % 3, w = (i + 2) % 3;
    a = std::atan2(m(w, u), m(u, u));
  }
  Eigen::Vector3d s1(nearest_turn(a, prev[0]), nearest_turn(b, prev[1]), nearest_turn(c, prev[2]));
  Eigen::Vector3d s2(nearest_turn(a + std::numbers::pi, prev[0]),
                     nearest_turn(std::numbers::pi - b, prev[1]),
                     nearest_turn(c + std::numbers::pi, prev[2]));
  const Eigen::Vector3d best = (s1 - prev).squaredNorm() <= (s2 - prev).squaredNorm() ? s1 : s2;
  return best / kDeg;
}

namespace {

// The nearest rotation by SVD: R = U V^T, the last column of U flipped when det(U V^T) < 0.
Eigen::Matrix3d nearest_rotation_svd(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) *= -1.0;
  return u * v.transpose();
}

}  // namespace

// For det M > 0 the nearest rotation is the orthogonal factor U of the polar decomposition
// M = U P (P symmetric positive definite), which is the SVD's U V^T. Newton's iteration
// R <- (g R + R^-T / g) / 2 converges to it quadratically from R = M (Higham 1986), with the
// Frobenius scaling g = sqrt(|R^-1|_F / |R|_F) while far from orthogonal and g = 1 near the end.
// R^-T is the cofactor matrix over the determinant (rows: cross products of the other two rows).
// A blend of nearby rotations takes a few steps of some 60 flops each, where a Jacobi SVD cost
// the decode a tenth of a 300-frame command (issue 21's profile). It agrees with the SVD to
// rounding (tests/motion: Rotation.NearestRotation*). A matrix with det <= 0 or near-singular (a
// reflection, a blend of opposed rotations), or one that does not converge in 40 steps, takes
// the SVD.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m) {
  const double scale = m.norm();
  if (!(scale > 0.0) || !std::isfinite(scale)) return nearest_rotation_svd(m);
  Eigen::Matrix3d r = m / scale;  // |r|_F = 1: the determinant test below is scale-free
  if (!(r.determinant() > 1e-6)) return nearest_rotation_svd(m);
  // The cofactor matrix of a (a^-T det a) and det a.
  auto cofactors = [](const Eigen::Matrix3d& a, double& det) {
    Eigen::Matrix3d cof;
    cof.row(0) = a.row(1).cross(a.row(2));
    cof.row(1) = a.row(2).cross(a.row(0));
    cof.row(2) = a.row(0).cross(a.row(1));
    det = a.row(0).dot(cof.row(0));
    return cof;
  };
  bool scaled = true;
  for (int step = 0; step < 40; ++step) {
    double det = 0.0;
    const Eigen::Matrix3d cof = cofactors(r, det);
    if (!(det > 0.0)) return nearest_rotation_svd(m);
    const Eigen::Matrix3d inv_t = cof / det;  // r^-T
    const double g = scaled ? std::sqrt(std::sqrt(inv_t.squaredNorm() / r.squaredNorm())) : 1.0;
    const Eigen::Matrix3d next = 0.5 * (g * r + inv_t / g);
    const double change = (next - r).norm();
    r = next;
    if (change < 1e-2) scaled = false;
    if (change < 1e-10) {
      // Quadratic convergence: the error after this step is about change^2, below rounding.
      // One more unscaled step settles the last bits.
      const Eigen::Matrix3d last = cofactors(r, det);
      return 0.5 * (r + last / det);
    }
  }
  return nearest_rotation_svd(m);
}

}  // namespace mamm::motion
