// H4 with four parallel linear actuators (Pierrot and Company 1999; the version
// calibrated by Renaud et al. 2003). Derivation: docs/mechanisms/h4.md.
//
// Base frame R_B: z_B along the (vertical) actuators, up. Actuator i carries the
// joint A_i = (a_ix, a_iy, q_i + q0_i). The travelling plate is two side parts
// that only translate, joined by a central bar of length 2d through two revolute
// joints of axis z_B at C_1 = E + Rz(theta) (-d, 0, 0) and C_2 = E + Rz(theta) (d, 0, 0);
// legs 1, 2 end on side part 1 at B_1,2 = C_1 -+ (0, s, 0), legs 3, 4 on side part 2 at
// B_3,4 = C_2 -+ (0, s, 0). Each leg is a parallelogram of length L_i below its actuator.
// Pose X = (x, y, z, theta): the centre E of the central bar and its angle.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "pmcal/core/kernel_model.hpp"

namespace pmcal::h4 {

struct H4Kernel {
  static constexpr int kActuators = 4;
  static constexpr int kPoseDim = 4;
  static constexpr int kParams = 20;
  static constexpr int kRods = 8;
  // xi layout: a_i (x, y) at 2 i, q0_i at 8 + i, L_i at 12 + i, then d, s, radius, spacing.
  static constexpr int kA = 0, kQ0 = 8, kL = 12, kD = 16, kS = 17, kRadius = 18, kSpacing = 19;

  static std::string Name() { return "h4"; }
  static std::vector<std::string> PoseNames() { return {"x", "y", "z", "theta"}; }

  /// Actuators at the corners of a 0.8 m x 0.6 m rectangle; a1_x, a1_y, a2_x and q0_1
  /// are fixed by default: they place the base frame (origin and x axis), which no
  /// measurement of the mechanism can do.
  static std::vector<ParameterInfo> Parameters() {
    std::vector<ParameterInfo> info;
    const double a[4][2] = {{-0.4, -0.3}, {-0.4, 0.3}, {0.4, -0.3}, {0.4, 0.3}};
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 2; ++k) {
        const bool gauge = (i == 0) || (i == 1 && k == 0);
        info.push_back({fmt::format("a{}_{}", i + 1, k == 0 ? 'x' : 'y'), a[i][k], "m",
                        fmt::format("{} of actuator axis {}", k == 0 ? "x" : "y", i + 1), gauge});
      }
    for (int i = 0; i < 4; ++i)
      info.push_back({fmt::format("q0_{}", i + 1), 0.0, "m",
                      fmt::format("encoder offset of actuator {}", i + 1), i == 0});
    for (int i = 0; i < 4; ++i)
      info.push_back({fmt::format("L{}", i + 1), 0.8, "m", fmt::format("length of leg {}", i + 1), false, 0.0});
    info.push_back({"d", 0.10, "m", "half length of the central bar (between its revolute joints)", false, 0.0});
    info.push_back({"s", 0.08, "m", "half spacing of the two joints of a side part, along y_B", false, 0.0});
    info.push_back({"rod_radius", 0.008, "m", "radius of each parallelogram rod", true, 0.0});
    info.push_back({"rod_spacing", 0.08, "m", "distance between the two rods of a leg, along x_B", true, 0.0});
    return info;
  }
  static PoseBox Workspace() {
    const double t = M_PI / 3;
    return {Eigen::Vector4d(-0.15, -0.15, -0.75, -t), Eigen::Vector4d(0.15, 0.15, -0.45, t)};
  }

  /// B_i, the platform-side joint of leg i, in R_B.
  template <typename T>
  static void PlatformJoint(const T* xi, const T* X, int i, T* p_BBi) {
    using std::cos;
    using std::sin;
    const T side = i < 2 ? T(-1) : T(1);  // C_1 for legs 1, 2; C_2 for legs 3, 4
    const T sy = i % 2 == 0 ? T(-1) : T(1);
    const T c = cos(X[3]), sn = sin(X[3]);
    p_BBi[0] = X[0] + side * xi[kD] * c;
    p_BBi[1] = X[1] + side * xi[kD] * sn + sy * xi[kS];
    p_BBi[2] = X[2];
  }

  /// q_i + q0_i = B_iz + rho_i, rho_i = sqrt(L_i^2 - (B_ix - a_ix)^2 - (B_iy - a_iy)^2).
  template <typename T>
  static int Ikm(const T* xi, const T* X, T* q) {
    using std::sqrt;
    for (int i = 0; i < 4; ++i) {
      T B[3];
      PlatformJoint(xi, X, i, B);
      const T dx = B[0] - xi[kA + 2 * i], dy = B[1] - xi[kA + 2 * i + 1];
      const T r = xi[kL + i] * xi[kL + i] - dx * dx - dy * dy;
      if (!(r > T(1e-12))) return i + 1;  // leg horizontal or too short: singular
      q[i] = B[2] + sqrt(r) - xi[kQ0 + i];
    }
    return 0;
  }

  /// Row i: dq_i/dX = (u_i / u_iz) . dB_i/dX, u_i = A_i B_i / L_i (see h4.md).
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    for (int i = 0; i < 4; ++i) {
      T B[3];
      PlatformJoint(xi, X, i, B);
      const T dx = B[0] - xi[kA + 2 * i], dy = B[1] - xi[kA + 2 * i + 1];
      const T rho = sqrt(xi[kL + i] * xi[kL + i] - dx * dx - dy * dy);  // = -L_i u_iz
      const T side = i < 2 ? T(-1) : T(1);
      const T dBx_dtheta = -side * xi[kD] * sin(X[3]);
      const T dBy_dtheta = side * xi[kD] * cos(X[3]);
      T* row = J + 4 * i;
      row[0] = -dx / rho;
      row[1] = -dy / rho;
      row[2] = T(1);
      row[3] = row[0] * dBx_dtheta + row[1] * dBy_dtheta;
    }
  }

  /// The Jacobian method: J from the legs' directions; equal actuator displacements
  /// move the platform along z_B, so x_B comes from the camera pose.
  static constexpr ::pmcal::LegJacobian kLegJacobian = ::pmcal::LegJacobian::kFromDirections;
  static constexpr ::pmcal::BaseAxisX kBaseAxisX = ::pmcal::BaseAxisX::kCameraPose;

  /// J from measured leg directions u_i (A_i to B_i, in R_B): row i is
  /// (u_ix / u_iz, u_iy / u_iz, 1, NaN); the theta column also needs d and theta,
  /// which the directions do not give, so it is left undetermined.
  template <typename T>
  static void JacobianFromDirections(const T*, const T* u, T* J) {
    for (int i = 0; i < 4; ++i) {
      const T* ui = u + 3 * i;
      J[4 * i + 0] = ui[0] / ui[2];
      J[4 * i + 1] = ui[1] / ui[2];
      J[4 * i + 2] = T(1);
      J[4 * i + 3] = T(std::numeric_limits<double>::quiet_NaN());
    }
  }

  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    T q[4];
    Ikm(xi, X, q);
    for (int rod = 0; rod < kRods; ++rod) {
      const int i = RodLeg(rod);
      const T dx = (rod % 2 == 0 ? T(-0.5) : T(0.5)) * xi[kSpacing];
      T* e = ends + 6 * rod;
      e[0] = xi[kA + 2 * i] + dx;
      e[1] = xi[kA + 2 * i + 1];
      e[2] = q[i] + xi[kQ0 + i];
      PlatformJoint(xi, X, i, e + 3);
      e[3] += dx;
    }
  }

  template <typename T>
  static void EndEffector(const T*, const T* X, T* p_BE, T* R_BE) {
    using std::cos;
    using std::sin;
    for (int k = 0; k < 3; ++k) p_BE[k] = X[k];
    const T c = cos(X[3]), s = sin(X[3]);
    const T R[9] = {c, s, T(0), -s, c, T(0), T(0), T(0), T(1)};  // column-major Rz(theta)
    for (int k = 0; k < 9; ++k) R_BE[k] = R[k];
  }

  /// The inverse of EndEffector(): theta is the angle of R_BE about z_B.
  template <typename T>
  static void PoseFromEndEffector(const T*, const T* p_BE, const T* R_BE, T* X) {
    using std::atan2;
    for (int k = 0; k < 3; ++k) X[k] = p_BE[k];
    X[3] = atan2(R_BE[1], R_BE[0]);
  }

  /// A full end-effector turn is theta = 2 pi.
  template <typename T>
  static void PosePeriods(const T*, T* period) {
    period[0] = period[1] = period[2] = T(0);
    period[3] = T(2 * M_PI);
  }

  static int RodLeg(int rod) { return rod / 2; }
  /// Rods 2i and 2i+1 are the two sides of leg i's parallelogram: parallel at every pose.
  static std::vector<std::vector<int>> ParallelRodGroups() { return {{0, 1}, {2, 3}, {4, 5}, {6, 7}}; }
  static double RodRadius(const double* xi, int) { return xi[kRadius]; }

  /// URDF (docs/urdf.md): four carriages sliding along z_B carry A_i = (a_ix, a_iy, q0_i)
  /// at q = 0; parallelogram legs of length L_i; legs 1, 2 end on side part 0 at
  /// B = (0, -+s, 0) from C_1, legs 3, 4 on side part 1 from C_2. The parts keep R_B's
  /// axes; E, on the central bar, is turned by theta, with C_1,2 at (-+d, 0, 0) in E.
  static UrdfGeometry Urdf(const double* xi, const double* X) {
    UrdfGeometry g;
    for (int i = 0; i < 4; ++i) {
      UrdfLeg leg;
      leg.actuator = UrdfLeg::Actuator::kPrismatic;
      leg.axis_B = Eigen::Vector3d::UnitZ();
      leg.p_BA = Eigen::Vector3d(xi[kA + 2 * i], xi[kA + 2 * i + 1], xi[kQ0 + i]);
      leg.p_BO = leg.p_BA;
      leg.part = i / 2;
      leg.p_PB = Eigen::Vector3d(0.0, i % 2 == 0 ? -xi[kS] : xi[kS], 0.0);
      leg.rod_length = xi[kL + i];
      leg.rod_radius = xi[kRadius];
      leg.rod_spacing = xi[kSpacing];
      leg.spacing_axis_B = Eigen::Vector3d::UnitX();
      g.legs.push_back(leg);
    }
    const Eigen::Matrix3d R_EB =
        Eigen::AngleAxisd(-X[3], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (const double side : {-1.0, 1.0}) {
      Eigen::Isometry3d X_EP = Eigen::Isometry3d::Identity();
      X_EP.linear() = R_EB;
      X_EP.translation() = Eigen::Vector3d(side * xi[kD], 0.0, 0.0);
      g.X_EP.push_back(X_EP);
    }
    // The central bar, C_1 to C_2 along x_E: drawn, and its length checked against d.
    Eigen::Isometry3d X_EC = Eigen::Isometry3d::Identity();
    X_EC.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    g.cylinders.push_back({"central_bar", kBarRadius, 2 * xi[kD], X_EC});
    return g;
  }

  /// a_i and q0_i from A_i, L_i from leg i, d from part 0's place in E, s from B_1,
  /// the rod radius and spacing from leg 1.
  static void FromUrdf(const UrdfGeometry& g, double* xi) {
    for (int i = 0; i < 4; ++i) {
      xi[kA + 2 * i] = g.legs[i].p_BA.x();
      xi[kA + 2 * i + 1] = g.legs[i].p_BA.y();
      xi[kQ0 + i] = g.legs[i].p_BA.z();
      xi[kL + i] = g.legs[i].rod_length;
    }
    xi[kD] = -g.X_EP[0].translation().x();
    xi[kS] = -g.legs[0].p_PB.y();
    xi[kRadius] = g.legs[0].rod_radius;
    xi[kSpacing] = g.legs[0].rod_spacing;
  }

 private:
  static constexpr double kBarRadius = 0.015;  // m, drawn only
};

using H4Model = KernelModel<H4Kernel>;

}  // namespace pmcal::h4

// Instantiated once per binary: in h4/model.cpp for the tests and benchmarks that
// link pmcal::kernel_h4, and in its plugin; elsewhere the Jet code is not compiled again.
extern template class pmcal::KernelModel<pmcal::h4::H4Kernel>;
