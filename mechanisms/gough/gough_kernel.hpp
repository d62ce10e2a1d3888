// 6-6 Gough-Stewart platform. Base anchors a_i (in R_B), platform anchors b_i (in
// the platform frame P), leg lengths l_i = l0_i + q_i = |p + R b_i - a_i|.
// Pose X = (x, y, z, rx, ry, rz): p = (x, y, z) and R = exp([r]x), r a rotation vector.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <ceres/rotation.h>
#include <Eigen/Dense>
#include <fmt/format.h>

#include "pmcal/core/kernel_model.hpp"

namespace pmcal::gough {

struct GoughKernel {
  static constexpr int kActuators = 6;
  static constexpr int kPoseDim = 6;
  static constexpr int kParams = 43;
  static constexpr int kRods = 6;
  // xi layout: a_i at 3 i, b_i at 18 + 3 i, l0_i at 36 + i, then the leg radius.
  static constexpr int kA = 0, kB = 18, kL0 = 36, kRadius = 42;

  static std::string Name() { return "gough"; }
  static std::vector<std::string> PoseNames() { return {"x", "y", "z", "rx", "ry", "rz"}; }

  /// A realistic 6-6 platform: base anchors on a 0.5 m circle in pairs around 0, 120
  /// and 240 degrees, platform anchors on a 0.3 m circle in pairs around 60, 180 and
  /// 300 degrees (pairs 20 degrees apart); legs 0.75 m to 1.05 m (stroke 0.3 m).
  static std::vector<ParameterInfo> Parameters() {
    std::vector<ParameterInfo> info;
    const double deg = M_PI / 180;
    const char* axes = "xyz";
    for (int i = 0; i < 6; ++i) {
      const double angle = (120.0 * (i / 2) + (i % 2 == 0 ? -10.0 : 10.0)) * deg;
      const double a[3] = {0.5 * std::cos(angle), 0.5 * std::sin(angle), 0.0};
      for (int k = 0; k < 3; ++k)
        info.push_back({fmt::format("a{}_{}", i + 1, axes[k]), a[k], "m",
                        fmt::format("base anchor of leg {}, in the base frame", i + 1),
                        FixesFrame(i, k)});
    }
    for (int i = 0; i < 6; ++i) {
      const int pair = ((i + 5) % 6) / 2;  // legs 2,3 -> 60 deg; 4,5 -> 180; 6,1 -> 300
      const double centre = 60.0 + 120.0 * pair;
      const double angle = (centre + (i % 2 == 0 ? 10.0 : -10.0)) * deg;
      const double b[3] = {0.3 * std::cos(angle), 0.3 * std::sin(angle), 0.0};
      for (int k = 0; k < 3; ++k)
        info.push_back({fmt::format("b{}_{}", i + 1, axes[k]), b[k], "m",
                        fmt::format("platform anchor of leg {}, in the platform frame", i + 1),
                        FixesFrame(i, k)});
    }
    for (int i = 0; i < 6; ++i)
      info.push_back({fmt::format("l0_{}", i + 1), 0.75, "m",
                      fmt::format("length of leg {} at q{} = 0", i + 1, i + 1), false, 0.0});
    info.push_back({"leg_radius", 0.02, "m", "radius of the leg cylinders", true, 0.0});
    return info;
  }
  /// Whether coordinate k of anchor i is one of the six that place its frame
  /// (anchor 1, x and z of anchor 2, z of anchor 3): fixed by default, because a
  /// camera sees neither frame (docs/mechanisms/gough.md, Identifiability).
  static bool FixesFrame(int i, int k) { return i == 0 || (i == 1 && k != 1) || (i == 2 && k == 2); }

  static PoseBox Workspace() {
    Eigen::VectorXd lower(6), upper(6);
    lower << -0.10, -0.10, 0.75, -0.15, -0.15, -0.20;
    upper << 0.10, 0.10, 0.95, 0.15, 0.15, 0.20;
    return {lower, upper};
  }
  static PoseBox JointLimits() {
    return {Eigen::VectorXd::Constant(6, 0.0), Eigen::VectorXd::Constant(6, 0.30)};
  }

  /// p_BBi = p + R b_i: platform anchor i in the base frame.
  template <typename T>
  static void PlatformAnchor(const T* xi, const T* R, const T* X, int i, T* p_BBi) {
    const T* b = xi + kB + 3 * i;
    for (int r = 0; r < 3; ++r)
      p_BBi[r] = X[r] + R[r] * b[0] + R[r + 3] * b[1] + R[r + 6] * b[2];  // R column-major
  }

  template <typename T>
  static int Ikm(const T* xi, const T* X, T* q) {
    using std::sqrt;
    T R[9];
    ceres::AngleAxisToRotationMatrix(X + 3, R);
    for (int i = 0; i < 6; ++i) {
      T p_BBi[3];
      PlatformAnchor(xi, R, X, i, p_BBi);
      const T* a = xi + kA + 3 * i;
      const T l2 = (p_BBi[0] - a[0]) * (p_BBi[0] - a[0]) + (p_BBi[1] - a[1]) * (p_BBi[1] - a[1]) +
                   (p_BBi[2] - a[2]) * (p_BBi[2] - a[2]);
      if (!(l2 > T(1e-12))) return i + 1;
      q[i] = sqrt(l2) - xi[kL0 + i];
    }
    return 0;
  }

  /// Left Jacobian of SO(3): omega = J_l(r) dr/dt for R = exp([r]x), omega in R_B.
  template <typename T>
  static void LeftJacobian(const T* r, T* Jl) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T theta2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    T a, b;  // J_l = I + a [r]x + b [r]x^2
    if (theta2 < T(1e-10)) {
      a = T(0.5) - theta2 / T(24);
      b = T(1.0 / 6.0) - theta2 / T(120);
    } else {
      const T theta = sqrt(theta2);
      a = (T(1) - cos(theta)) / theta2;
      b = (theta - sin(theta)) / (theta2 * theta);
    }
    const T K[9] = {T(0), -r[2], r[1], r[2], T(0), -r[0], -r[1], r[0], T(0)};  // row-major [r]x
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        T K2 = T(0);
        for (int k = 0; k < 3; ++k) K2 += K[3 * i + k] * K[3 * k + j];
        Jl[3 * i + j] = T(i == j ? 1 : 0) + a * K[3 * i + j] + b * K2;
      }
  }

  /// Row i of dq/dX is (u_i, (R b_i) x u_i) J_l(r): the leg's Plucker coordinates
  /// (direction and moment about the platform origin), mapped from the twist to
  /// the rotation-vector rates.
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    using std::sqrt;
    T R[9], Jl[9];
    ceres::AngleAxisToRotationMatrix(X + 3, R);
    LeftJacobian(X + 3, Jl);
    for (int i = 0; i < 6; ++i) {
      T p_BBi[3];
      PlatformAnchor(xi, R, X, i, p_BBi);
      const T* a = xi + kA + 3 * i;
      const T d[3] = {p_BBi[0] - a[0], p_BBi[1] - a[1], p_BBi[2] - a[2]};
      const T l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const T u[3] = {d[0] / l, d[1] / l, d[2] / l};
      const T Rb[3] = {p_BBi[0] - X[0], p_BBi[1] - X[1], p_BBi[2] - X[2]};
      const T m[3] = {Rb[1] * u[2] - Rb[2] * u[1], Rb[2] * u[0] - Rb[0] * u[2],
                      Rb[0] * u[1] - Rb[1] * u[0]};
      T* row = J + 6 * i;
      for (int k = 0; k < 3; ++k) {
        row[k] = u[k];
        row[3 + k] = m[0] * Jl[k] + m[1] * Jl[3 + k] + m[2] * Jl[6 + k];
      }
    }
  }

  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    T R[9];
    ceres::AngleAxisToRotationMatrix(X + 3, R);
    for (int i = 0; i < 6; ++i) {
      for (int k = 0; k < 3; ++k) ends[6 * i + k] = xi[kA + 3 * i + k];
      PlatformAnchor(xi, R, X, i, ends + 6 * i + 3);
    }
  }

  template <typename T>
  static void EndEffector(const T*, const T* X, T* p_BE, T* R_BE) {
    for (int k = 0; k < 3; ++k) p_BE[k] = X[k];
    ceres::AngleAxisToRotationMatrix(X + 3, R_BE);
  }

  /// The Jacobian method: each actuator sets one rod's length, so row i of J is leg
  /// i's Pluecker line and the observed lines are the measured rows.
  static constexpr ::pmcal::LegJacobian kLegJacobian = ::pmcal::LegJacobian::kRowsAreLegLines;

  static int RodLeg(int rod) { return rod; }
  static double RodRadius(const double* xi, int) { return xi[kRadius]; }

  /// URDF (docs/urdf.md): six extensible legs, a universal joint at a_i on the base and
  /// a spherical joint at b_i on the platform, whose frame is the end-effector frame.
  static UrdfGeometry Urdf(const double* xi, const double*) {
    UrdfGeometry g;
    for (int i = 0; i < 6; ++i) {
      UrdfLeg leg;
      leg.actuator = UrdfLeg::Actuator::kPrismaticRod;
      leg.p_BA = Eigen::Vector3d(xi + kA + 3 * i);
      leg.base_revolutes = 2;
      leg.platform_revolutes = 3;
      leg.part = 0;
      leg.p_PB = Eigen::Vector3d(xi + kB + 3 * i);
      leg.rod_length = xi[kL0 + i];
      leg.rod_radius = xi[kRadius];
      g.legs.push_back(leg);
    }
    g.X_EP.push_back(Eigen::Isometry3d::Identity());
    return g;
  }

  /// a_i, b_i and l0_i from leg i; the radius from leg 1.
  static void FromUrdf(const UrdfGeometry& g, double* xi) {
    for (int i = 0; i < 6; ++i) {
      for (int k = 0; k < 3; ++k) {
        xi[kA + 3 * i + k] = g.legs[i].p_BA[k];
        xi[kB + 3 * i + k] = g.legs[i].p_PB[k];
      }
      xi[kL0 + i] = g.legs[i].rod_length;
    }
    xi[kRadius] = g.legs[0].rod_radius;
  }

  /// DKM by Newton on SE(3): the step (dp, dw) solves the Plucker-row system and the
  /// rotation is updated as R <- exp([dw]x) R, so it stays a rotation.
  static const char* Dkm(const double* xi, const double* q, const double* seed, double* X);
};

inline const char* GoughKernel::Dkm(const double* xi, const double* q, const double* seed,
                                    double* X) {
  constexpr int kMaxIterations = 50;
  constexpr double kTolerance = 1e-13;  // m, on every leg length
  Eigen::Vector3d p(seed[0], seed[1], seed[2]);
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(seed + 3, R.data());

  const auto residual = [&](const Eigen::Vector3d& p_, const Eigen::Matrix3d& R_,
                            Eigen::Matrix<double, 6, 6>* J) {
    Eigen::Matrix<double, 6, 1> f;
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d a(xi + kA + 3 * i), b(xi + kB + 3 * i);
      const Eigen::Vector3d Rb = R_ * b;
      const Eigen::Vector3d d = p_ + Rb - a;
      const double l = d.norm();
      f[i] = l - xi[kL0 + i] - q[i];
      if (J) {
        const Eigen::Vector3d u = d / l;
        J->row(i) << u.transpose(), Rb.cross(u).transpose();
      }
    }
    return f;
  };

  Eigen::Matrix<double, 6, 6> J;
  Eigen::Matrix<double, 6, 1> f = residual(p, R, &J);
  for (int it = 0; it < kMaxIterations && f.lpNorm<Eigen::Infinity>() >= kTolerance; ++it) {
    const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(J);
    if (lu.rank() < 6) return "singular configuration: the legs' Plucker lines are dependent";
    const Eigen::Matrix<double, 6, 1> step = -lu.solve(f);
    double t = 1.0;
    bool accepted = false;
    for (; t > 1e-6 && !accepted; t /= 2) {
      const Eigen::Vector3d dw = t * step.tail<3>();
      Eigen::Matrix3d dR;
      ceres::AngleAxisToRotationMatrix(dw.data(), dR.data());
      const Eigen::Vector3d p_new = p + t * step.head<3>();
      const Eigen::Matrix3d R_new = dR * R;
      Eigen::Matrix<double, 6, 6> J_new;
      const Eigen::Matrix<double, 6, 1> f_new = residual(p_new, R_new, &J_new);
      if (f_new.norm() < f.norm()) {
        p = p_new;
        R = R_new;
        f = f_new;
        J = J_new;
        accepted = true;
      }
    }
    if (!accepted) break;
  }
  if (!(f.lpNorm<Eigen::Infinity>() < 1e-10))
    return "Newton on SE(3) did not converge from the seed (no assembly near it)";
  for (int k = 0; k < 3; ++k) X[k] = p[k];
  ceres::RotationMatrixToAngleAxis(R.data(), X + 3);
  return nullptr;
}

using GoughModel = KernelModel<GoughKernel>;

}  // namespace pmcal::gough

// Instantiated once per binary: in gough/model.cpp for the tests and benchmarks that
// link pmcal::kernel_gough, and in its plugin; elsewhere the Jet code is not compiled again.
extern template class pmcal::KernelModel<pmcal::gough::GoughKernel>;
