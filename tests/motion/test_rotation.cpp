#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "mamm/motion/rotation.hpp"

using namespace mamm::motion;

namespace {
const std::array<std::array<int, 3>, 6> kOrders = {
    {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};

Eigen::Matrix3d axis_rotation(int axis, double deg) {
  return Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}
}  // namespace

TEST(Rotation, EulerIsIntrinsicInListedOrder) {
  // "Zrotation Yrotation Xrotation" with (30, 40, 50) means R = Rz(30) Ry(40) Rx(50).
  const std::array<int, 3> zyx = {2, 1, 0};
  const std::array<double, 3> deg = {30, 40, 50};
  const Eigen::Matrix3d expected =
      axis_rotation(2, 30) * axis_rotation(1, 40) * axis_rotation(0, 50);
  EXPECT_LT((euler_to_quaternion(zyx, deg).toRotationMatrix() - expected).norm(), 1e-12);
}

TEST(Rotation, EulerRoundTripEveryOrder) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-179.0, 179.0);
  for (const auto& order : kOrders) {
    for (int k = 0; k < 200; ++k) {
      const std::array<double, 3> deg = {u(rng), u(rng) / 2.0, u(rng)};
      const Eigen::Quaterniond q = euler_to_quaternion(order, deg);
      const Eigen::Vector3d back = quaternion_to_euler(q, order);
      const std::array<double, 3> b = {back[0], back[1], back[2]};
      EXPECT_LT((euler_to_quaternion(order, b).toRotationMatrix() - q.toRotationMatrix()).norm(),
                1e-9);
    }
  }
}

TEST(Rotation, EulerNearestToPreviousKeepsCurvesContinuous) {
  // A joint turning through 180° about Z must not jump by 360° between frames.
  const std::array<int, 3> zyx = {2, 1, 0};
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  for (double z = 0; z <= 400; z += 10) {
    const std::array<double, 3> deg = {z, 5, -3};
    const Eigen::Vector3d e = quaternion_to_euler(euler_to_quaternion(zyx, deg), zyx, prev);
    EXPECT_NEAR(e[0], z, 1e-6);
    EXPECT_NEAR(e[1], 5, 1e-6);
    EXPECT_NEAR(e[2], -3, 1e-6);
    prev = e;
  }
}

TEST(Rotation, GimbalLockStillReproducesTheRotation) {
  for (const auto& order : kOrders) {
    const std::array<double, 3> deg = {25, 90, -40};
    const Eigen::Quaterniond q = euler_to_quaternion(order, deg);
    const Eigen::Vector3d e = quaternion_to_euler(q, order, Eigen::Vector3d(20, 89, -40));
    const std::array<double, 3> b = {e[0], e[1], e[2]};
    EXPECT_LT((euler_to_quaternion(order, b).toRotationMatrix() - q.toRotationMatrix()).norm(),
              1e-7);
  }
}

TEST(Rotation, NearestRotationProjectsBlends) {
  const Eigen::Matrix3d a = axis_rotation(0, 10) * axis_rotation(1, 20);
  const Eigen::Matrix3d b = axis_rotation(0, 30) * axis_rotation(1, 25);
  const Eigen::Matrix3d r = nearest_rotation(0.5 * (a + b));
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_LT((nearest_rotation(a) - a).norm(), 1e-12);
  // A reflection is mapped to a proper rotation, never det = -1.
  EXPECT_NEAR(nearest_rotation(-a).determinant(), 1.0, 1e-12);
}

// The reference: the nearest rotation from Eigen's SVD, U V^T with det +1.
static Eigen::Matrix3d svd_rotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0.0) u.col(2) *= -1.0;
  return u * svd.matrixV().transpose();
}

TEST(Rotation, NearestRotationMatchesTheSvdOnBlends) {
  // Blends of 2-5 random rotations spread up to 160 degrees apart with random weights, as the
  // decoder meets them, scaled and perturbed: the polar factor must be the SVD's to rounding.
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0), w(0.05, 1.0);
  double worst = 0.0;
  for (int c = 0; c < 20000; ++c) {
    const double spread = 160.0 * (c % 17) / 16.0;
    const Eigen::Matrix3d base =
        Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    const int n = 2 + c % 4;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      m += w(rng) * base * Eigen::AngleAxisd(spread * 0.5 * u(rng) * M_PI / 180.0, axis);
    }
    if (c % 3 == 0) m += 1e-3 * Eigen::Matrix3d::NullaryExpr([&] { return u(rng); });
    if (!(m.determinant() > 0.0)) continue;
    const Eigen::Matrix3d r = nearest_rotation(m);
    worst = std::max(worst, (r - svd_rotation(m)).norm());
    ASSERT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-13) << c;
    ASSERT_NEAR(r.determinant(), 1.0, 1e-13) << c;
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Rotation, NearestRotationOfAKnownPolarProduct) {
  // M = R P with P symmetric positive definite: the nearest rotation is R exactly, at any scale.
  const Eigen::Matrix3d r = axis_rotation(2, 70) * axis_rotation(0, -35) * axis_rotation(1, 120);
  Eigen::Matrix3d a;
  a << 2.0, 0.3, -0.1, 0.3, 0.5, 0.2, -0.1, 0.2, 0.9;
  const Eigen::Matrix3d p = a * a.transpose() + 0.05 * Eigen::Matrix3d::Identity();
  for (const double s : {1e-6, 1.0, 1e6})
    EXPECT_LT((nearest_rotation(s * r * p) - r).norm(), 1e-12);
  // Singular, zero and non-finite inputs still give a rotation (the SVD's).
  Eigen::Matrix3d flat = r;
  flat.col(2).setZero();
  EXPECT_NEAR(nearest_rotation(flat).determinant(), 1.0, 1e-12);
  EXPECT_LT((nearest_rotation(flat) - svd_rotation(flat)).norm(), 1e-9);
  EXPECT_NEAR(nearest_rotation(Eigen::Matrix3d::Zero()).determinant(), 1.0, 1e-12);
}
