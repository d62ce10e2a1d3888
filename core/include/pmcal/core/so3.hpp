// Rotation vectors: the exponential and logarithm maps of SO(3) on double
// matrices (Jet code uses ceres/rotation.h instead).
#pragma once

#include <Eigen/Geometry>

namespace pmcal {

/// [v]x: skew(v) a = v x a.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

/// exp([w]x): the rotation by |w| about w / |w|.
inline Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  return angle < 1e-300 ? Eigen::Matrix3d::Identity()
                        : Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

/// The rotation vector of R, angle in [0, pi]: exp_so3(log_so3(R)) = R.
inline Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace pmcal
