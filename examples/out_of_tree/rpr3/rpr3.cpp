// A planar 3-RPR parallel robot, added to pmcal out of tree (docs/adding_a_mechanism.md).
//
// Three legs, each a prismatic actuator between a base revolute joint A_i and a
// platform revolute joint B_i, all axes along z_B. The platform moves in the plane
// z_B = 0 with three degrees of freedom.
//
// Base frame R_B: z_B normal to the plane of motion, up (toward the camera); origin
// and x_B set by A_1 and A_2 (x_B along A_1 A_2, through A_1 = (a1_x, a1_y)).
// End-effector frame R_E: on the platform, z_E = z_B, origin and x_E set by B_1 and
// B_2 through their coordinates b_i in R_E. Pose X = (x, y, theta):
//   p_BE = (x, y, 0),  R_BE = Rz(theta).
// Leg i:  p_BBi = p_BE + R_BE p_EBi,  rho_i = |p_BBi - p_BAi|,  q_i = rho_i - l0_i,
// where l0_i is the leg's length at q_i = 0 (the encoder offset).
// Singular where the three leg lines meet in one point or are all parallel; not in the
// workspace box, since the nominal platform triangle is turned 90 degrees from the base's.
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "pmcal/core/kernel_model.hpp"
#include "pmcal/core/plugin.hpp"

namespace rpr3 {

struct Rpr3Kernel {
  static constexpr int kActuators = 3;
  static constexpr int kPoseDim = 3;
  static constexpr int kParams = 16;
  static constexpr int kRods = 3;
  // xi layout: p_BAi (x, y) at kA + 2 i, p_EBi (x, y) at kB + 2 i, l0_i at kL0 + i, the radius.
  static constexpr int kA = 0, kB = 6, kL0 = 12, kRadius = 15;

  static std::string Name() { return "rpr3"; }
  static std::vector<std::string> PoseNames() { return {"x", "y", "theta"}; }

  /// Base joints on a triangle of circumradius ~0.5 m, platform joints on one of
  /// 0.15 m turned by 90 degrees. Fixed by default: a1_x, a1_y, a2_y (the base frame's
  /// origin and x axis in the plane) and b1_x, b1_y, b2_x (the end-effector frame's on the
  /// platform). No measurement can tell these: moving a frame in the plane moves the
  /// camera pose or the board offset instead. The rod radius only describes the images.
  static std::vector<pmcal::ParameterInfo> Parameters() {
    const double a[3][2] = {{-0.45, -0.25}, {0.45, -0.25}, {0.0, 0.5}};
    const double b[3][2] = {{0.075, -0.13}, {0.075, 0.13}, {-0.15, 0.0}};
    std::vector<pmcal::ParameterInfo> info;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 2; ++k) {
        const bool gauge = i == 0 || (i == 1 && k == 1);
        info.push_back({fmt::format("a{}_{}", i + 1, k == 0 ? 'x' : 'y'), a[i][k], "m",
                        fmt::format("{} of base joint A_{} in R_B", k == 0 ? "x" : "y", i + 1),
                        gauge});
      }
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 2; ++k) {
        const bool gauge = i == 0 || (i == 1 && k == 0);
        info.push_back({fmt::format("b{}_{}", i + 1, k == 0 ? 'x' : 'y'), b[i][k], "m",
                        fmt::format("{} of platform joint B_{} in R_E", k == 0 ? "x" : "y", i + 1),
                        gauge});
      }
    for (int i = 0; i < 3; ++i)
      info.push_back({fmt::format("l0_{}", i + 1), 0.30, "m",
                      fmt::format("length A_{0} B_{0} of leg {0} at q{0} = 0", i + 1), false, 0.0});
    info.push_back({"rod_radius", 0.02, "m", "radius of each leg's cylinder", true, 0.0});
    return info;
  }

  static pmcal::PoseBox Workspace() {
    return {Eigen::Vector3d(-0.1, -0.1, -0.35), Eigen::Vector3d(0.1, 0.1, 0.35)};
  }

  /// Stroke of each actuator: over the workspace the legs are 0.34 to 0.72 m long.
  static pmcal::PoseBox JointLimits() {
    return {Eigen::Vector3d::Constant(0.0), Eigen::Vector3d::Constant(0.45)};
  }

  /// p_BBi, the platform joint of leg i in R_B.
  template <typename T>
  static void PlatformJoint(const T* xi, const T* X, int i, T* p_BBi) {
    using std::cos;
    using std::sin;
    const T c = cos(X[2]), s = sin(X[2]);
    const T& bx = xi[kB + 2 * i];
    const T& by = xi[kB + 2 * i + 1];
    p_BBi[0] = X[0] + c * bx - s * by;
    p_BBi[1] = X[1] + s * bx + c * by;
  }

  /// q_i = |p_BBi - p_BAi| - l0_i.
  template <typename T>
  static int Ikm(const T* xi, const T* X, T* q) {
    using std::sqrt;
    for (int i = 0; i < 3; ++i) {
      T B[2];
      PlatformJoint(xi, X, i, B);
      const T dx = B[0] - xi[kA + 2 * i], dy = B[1] - xi[kA + 2 * i + 1];
      const T rho2 = dx * dx + dy * dy;
      if (!(rho2 > T(kMinRho2))) return i + 1;  // A_i = B_i; also guards the Jets' sqrt(0)
      q[i] = sqrt(rho2) - xi[kL0 + i];
    }
    return 0;
  }

  /// J = dq/dX. With u_i = (p_BBi - p_BAi) / rho_i and r_i = R_BE p_EBi:
  /// dq_i = u_i . (dp + dtheta z_B x r_i), so row i is (u_ix, u_iy, r_ix u_iy - r_iy u_ix).
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T c = cos(X[2]), s = sin(X[2]);
    for (int i = 0; i < 3; ++i) {
      const T& bx = xi[kB + 2 * i];
      const T& by = xi[kB + 2 * i + 1];
      const T rx = c * bx - s * by, ry = s * bx + c * by;  // r_i = R_BE p_EBi
      const T dx = X[0] + rx - xi[kA + 2 * i], dy = X[1] + ry - xi[kA + 2 * i + 1];
      const T rho = sqrt(dx * dx + dy * dy);
      const T ux = dx / rho, uy = dy / rho;
      T* row = J + 3 * i;
      row[0] = ux;
      row[1] = uy;
      row[2] = rx * uy - ry * ux;
    }
  }

  /// Leg i is one cylinder from A_i to B_i, in the plane z_B = 0.
  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    for (int i = 0; i < kRods; ++i) {
      T* e = ends + 6 * i;
      e[0] = xi[kA + 2 * i];
      e[1] = xi[kA + 2 * i + 1];
      e[2] = T(0);
      PlatformJoint(xi, X, i, e + 3);
      e[5] = T(0);
    }
  }

  template <typename T>
  static void EndEffector(const T*, const T* X, T* p_BE, T* R_BE) {
    using std::cos;
    using std::sin;
    p_BE[0] = X[0];
    p_BE[1] = X[1];
    p_BE[2] = T(0);
    const T c = cos(X[2]), s = sin(X[2]);
    const T R[9] = {c, s, T(0), -s, c, T(0), T(0), T(0), T(1)};  // column-major Rz(theta)
    for (int k = 0; k < 9; ++k) R_BE[k] = R[k];
  }

  /// The inverse of EndEffector(): theta is the angle of R_BE about z_B. The parts of
  /// the frame a planar pose cannot hold (z, tilt) are left to the identifiers.
  template <typename T>
  static void PoseFromEndEffector(const T*, const T* p_BE, const T* R_BE, T* X) {
    using std::atan2;
    X[0] = p_BE[0];
    X[1] = p_BE[1];
    X[2] = atan2(R_BE[1], R_BE[0]);
  }

  /// A full turn of the platform is theta = 2 pi.
  template <typename T>
  static void PosePeriods(const T*, T* period) {
    period[0] = period[1] = T(0);
    period[2] = T(2 * M_PI);
  }

  /// What the `jacobian` identifier measures J from: row i is leg i's line.
  static constexpr pmcal::LegJacobian kLegJacobian = pmcal::LegJacobian::kRowsAreLegLines;

  static int RodLeg(int rod) { return rod; }
  static double RodRadius(const double* xi, int) { return xi[kRadius]; }
  // No Dkm: KernelModel solves the DKM by Newton from the workspace centre (or a seed).
  // No JacobianFromDirections: row i's rotation entry needs r_i, i.e. theta, which the
  // leg directions alone do not give. Row i is leg i's line (u_i, r_i x u_i) in twist
  // coordinates (kLegJacobian), which the `jacobian` identifier reads from the observed lines.

 private:
  static constexpr double kMinRho2 = 1e-12;  // m^2
};

using Rpr3Model = pmcal::KernelModel<Rpr3Kernel>;

}  // namespace rpr3

PMCAL_MECHANISM_PLUGIN(rpr3::Rpr3Model, "rpr3", "0.1.0",
                       "planar 3-RPR: three prismatic legs between base and platform revolute joints")
