// The I4 (Krut et al. 2003) as modelled in docs/mechanisms/i4.md, after
// Renaud et al. 2004, section II, with the errata of docs/mechanisms/i4.md.
//
// Base frame R_B: x_B along the actuators, z_B up, origin centred between the two
// actuator lines. Pose X = (X, Y, Z, T): the position of E and the plate-part
// offset T (a length; the end-effector angle is T / r_pinion).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "pmcal/core/kernel_model.hpp"

namespace pmcal::i4 {

struct I4Kernel {
  static constexpr int kActuators = 4;
  static constexpr int kPoseDim = 4;
  static constexpr int kParams = 10;
  static constexpr int kRods = 8;  // each leg is a parallelogram: two rods
  enum Param { H, Q02, Q03, Q04, S, D, L, R_PINION, ROD_RADIUS, ROD_SPACING };
  static constexpr double kNominalPinionRadius = 0.025;  // m; sets the range of T in Workspace()

  static std::string Name() { return "i4"; }
  static std::vector<std::string> PoseNames() { return {"X", "Y", "Z", "T"}; }
  static std::vector<ParameterInfo> Parameters() {
    // Nominal values: the a priori set of Table I, split as in docs/mechanisms/i4.md.
    return {
        {"H", 0.400, "m", "half distance between the two actuator lines", false, 0.0},
        {"q02", 1.4232, "m", "encoder offset of actuator 2 (q01 = 0)"},
        {"q03", 0.000, "m", "encoder offset of actuator 3"},
        {"q04", 1.4208, "m", "encoder offset of actuator 4"},
        {"S", 0.080, "m", "half x-spacing of the platform joints B_i", false, 0.0},
        {"D", 0.0536, "m", "half y-spacing of the platform joints B_i", false, 0.0},
        {"L", 1.001, "m", "leg (rod) length", false, 0.0},
        {"r_pinion", kNominalPinionRadius, "m", "pinion radius: end-effector angle = T / r_pinion", true, 0.0},
        {"rod_radius", 0.008, "m", "radius of each parallelogram rod", true, 0.0},
        {"rod_spacing", 0.100, "m", "distance between the two rods of a leg, along x_B", true, 0.0},
    };
  }
  static PoseBox Workspace() {
    // 500 x 400 x 400 mm and a full end-effector turn (T = +-pi r_pinion).
    const double t = M_PI * kNominalPinionRadius;
    PoseBox box{Eigen::Vector4d(0.50, -0.20, -0.80, -t), Eigen::Vector4d(1.00, 0.20, -0.40, t)};
    return box;
  }

  // Joint centres on the platform (docs/mechanisms/i4.md):
  //   B_1 = (X - S + T, Y - D, Z)   B_2 = (X + S + T, Y - D, Z)
  //   B_3 = (X - S - T, Y + D, Z)   B_4 = (X + S - T, Y + D, Z)
  // and on the actuators A_i = (q_i + q0_i, -+H, 0).
  template <typename T>
  static int Ikm(const T* xi, const T* X, T* q) {
    using std::sqrt;
    const T& x = X[0];
    const T& y = X[1];
    const T& z = X[2];
    const T& t = X[3];
    const T r1 = xi[L] * xi[L] - (y + xi[H] - xi[D]) * (y + xi[H] - xi[D]) - z * z;
    const T r3 = xi[L] * xi[L] - (y - xi[H] + xi[D]) * (y - xi[H] + xi[D]) - z * z;
    // A vanishing radicand is the singularity u_x = 0: outside the workspace too.
    if (!(r1 > T(kMinRadicand))) return 1;
    if (!(r3 > T(kMinRadicand))) return 3;
    const T rho1 = sqrt(r1), rho3 = sqrt(r3);
    q[0] = x - xi[S] + t - rho1;
    q[1] = x + xi[S] + t + rho1 - xi[Q02];
    q[2] = x - xi[S] - t - rho3 - xi[Q03];
    q[3] = x + xi[S] - t + rho3 - xi[Q04];
    return 0;
  }

  /// Eq. (4): row i is (1, u_iy / u_ix, u_iz / u_ix, s_i), s = (+1, +1, -1, -1);
  /// legs 2 and 4 mirror legs 1 and 3.
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    using std::sqrt;
    const T& y = X[1];
    const T& z = X[2];
    const T u1y = y + xi[H] - xi[D], u3y = y - xi[H] + xi[D];  // A_i B_i, up to the factor 1/L
    const T u1x = sqrt(xi[L] * xi[L] - u1y * u1y - z * z);
    const T u3x = sqrt(xi[L] * xi[L] - u3y * u3y - z * z);
    const T rows[4][4] = {{T(1), u1y / u1x, z / u1x, T(1)},
                          {T(1), -u1y / u1x, -z / u1x, T(1)},
                          {T(1), u3y / u3x, z / u3x, T(-1)},
                          {T(1), -u3y / u3x, -z / u3x, T(-1)}};
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) J[4 * i + j] = rows[i][j];
  }

  /// Two rods per leg, offset by +-rod_spacing/2 along x_B from the leg's A_i B_i.
  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    T q[4];
    Ikm(xi, X, q);
    const T q0[4] = {T(0), xi[Q02], xi[Q03], xi[Q04]};
    const T sx[4] = {-xi[S] + X[3], xi[S] + X[3], -xi[S] - X[3], xi[S] - X[3]};
    const T ay[4] = {-xi[H], -xi[H], xi[H], xi[H]};
    const T by[4] = {X[1] - xi[D], X[1] - xi[D], X[1] + xi[D], X[1] + xi[D]};
    for (int rod = 0; rod < kRods; ++rod) {
      const int i = RodLeg(rod);
      const T dx = (rod % 2 == 0 ? T(-0.5) : T(0.5)) * xi[ROD_SPACING];
      T* e = ends + 6 * rod;
      e[0] = q[i] + q0[i] + dx;  // A_i
      e[1] = ay[i];
      e[2] = T(0);
      e[3] = X[0] + sx[i] + dx;  // B_i
      e[4] = by[i];
      e[5] = X[2];
    }
  }

  template <typename T>
  static void EndEffector(const T* xi, const T* X, T* p_BE, T* R_BE) {
    using std::cos;
    using std::sin;
    const T theta = X[3] / xi[R_PINION];
    p_BE[0] = X[0];
    p_BE[1] = X[1];
    p_BE[2] = X[2];
    const T c = cos(theta), s = sin(theta);
    const T R[9] = {c, s, T(0), -s, c, T(0), T(0), T(0), T(1)};  // column-major Rz(theta)
    for (int k = 0; k < 9; ++k) R_BE[k] = R[k];
  }

  /// The inverse of EndEffector(): T = r_pinion * (angle of R_BE about z_B).
  template <typename T>
  static void PoseFromEndEffector(const T* xi, const T* p_BE, const T* R_BE, T* X) {
    using std::atan2;
    for (int k = 0; k < 3; ++k) X[k] = p_BE[k];
    X[3] = xi[R_PINION] * atan2(R_BE[1], R_BE[0]);
  }

  /// The Jacobian method: J from the legs' directions (eq. 4), x_B from the board's
  /// travel under equal actuator displacements (section III.B.1).
  static constexpr ::pmcal::LegJacobian kLegJacobian = ::pmcal::LegJacobian::kFromDirections;
  static constexpr ::pmcal::BaseAxisX kBaseAxisX = ::pmcal::BaseAxisX::kEqualDisplacements;

  /// Eq. (4) from measured leg directions: row i is (1, u_iy / u_ix, u_iz / u_ix, s_i).
  template <typename T>
  static void JacobianFromDirections(const T*, const T* u, T* J) {
    const double s[4] = {1, 1, -1, -1};
    for (int i = 0; i < 4; ++i) {
      const T* ui = u + 3 * i;
      J[4 * i + 0] = T(1);
      J[4 * i + 1] = ui[1] / ui[0];
      J[4 * i + 2] = ui[2] / ui[0];
      J[4 * i + 3] = T(s[i]);
    }
  }

  /// A full end-effector turn is T = 2 pi r_pinion.
  template <typename T>
  static void PosePeriods(const T* xi, T* period) {
    period[0] = period[1] = period[2] = T(0);
    period[3] = T(2 * M_PI) * xi[R_PINION];
  }

  static int RodLeg(int rod) { return rod / 2; }
  /// Rods 2i and 2i+1 are the two sides of leg i's parallelogram: parallel at every pose.
  static std::vector<std::vector<int>> ParallelRodGroups() { return {{0, 1}, {2, 3}, {4, 5}, {6, 7}}; }
  static double RodRadius(const double* xi, int) { return xi[ROD_RADIUS]; }

  /// URDF (docs/urdf.md): four carriages sliding along x_B carry A_i = (q0_i, -+H, 0) at
  /// q = 0; parallelogram legs of length L; legs 1, 2 end on plate part 0 at
  /// B = (-+S, -D, 0), legs 3, 4 on part 1 at (-+S, +D, 0), both parts with R_B's axes,
  /// at (X + T, Y, Z) and (X - T, Y, Z); E turned by T / r_pinion, carrying the pinion.
  static UrdfGeometry Urdf(const double* xi, const double* X) {
    UrdfGeometry g;
    const double q0[4] = {0.0, xi[Q02], xi[Q03], xi[Q04]};
    for (int i = 0; i < 4; ++i) {
      UrdfLeg leg;
      leg.actuator = UrdfLeg::Actuator::kPrismatic;
      leg.axis_B = Eigen::Vector3d::UnitX();
      leg.p_BA = Eigen::Vector3d(q0[i], i < 2 ? -xi[H] : xi[H], 0.0);
      leg.p_BO = leg.p_BA;
      leg.part = i / 2;
      leg.p_PB = Eigen::Vector3d(i % 2 == 0 ? -xi[S] : xi[S], i < 2 ? -xi[D] : xi[D], 0.0);
      leg.rod_length = xi[L];
      leg.rod_radius = xi[ROD_RADIUS];
      leg.rod_spacing = xi[ROD_SPACING];
      leg.spacing_axis_B = Eigen::Vector3d::UnitX();
      g.legs.push_back(leg);
    }
    // X_EP_k = X_BE^-1 X_BP_k, R_BP_k = I, p_BP_k = (X +- T, Y, Z): p_EP_k = R_BE^T (+-T, 0, 0).
    const Eigen::Matrix3d R_EB = Eigen::AngleAxisd(X[3] / xi[R_PINION], Eigen::Vector3d::UnitZ())
                                     .toRotationMatrix()
                                     .transpose();
    for (const double sign : {1.0, -1.0}) {
      Eigen::Isometry3d X_EP = Eigen::Isometry3d::Identity();
      X_EP.linear() = R_EB;
      X_EP.translation() = R_EB * Eigen::Vector3d(sign * X[3], 0.0, 0.0);
      g.X_EP.push_back(X_EP);
    }
    g.cylinders.push_back({"pinion", xi[R_PINION], kPinionLength, Eigen::Isometry3d::Identity()});
    return g;
  }

  /// Each parameter from one place: H from A_1, the offsets from A_2..A_4, S and D from
  /// B_1, L, the rod radius and spacing from leg 1, r_pinion from the pinion.
  static void FromUrdf(const UrdfGeometry& g, double* xi) {
    xi[H] = -g.legs[0].p_BA.y();
    xi[Q02] = g.legs[1].p_BA.x();
    xi[Q03] = g.legs[2].p_BA.x();
    xi[Q04] = g.legs[3].p_BA.x();
    xi[S] = -g.legs[0].p_PB.x();
    xi[D] = -g.legs[0].p_PB.y();
    xi[L] = g.legs[0].rod_length;
    xi[R_PINION] = g.cylinder("pinion").radius;
    xi[ROD_RADIUS] = g.legs[0].rod_radius;
    xi[ROD_SPACING] = g.legs[0].rod_spacing;
  }

  /// Eq. (5), with the Z line that inverts the IKM (docs/mechanisms/i4.md, Errata).
  static const char* Dkm(const double* xi, const double* q, const double*, double* X) {
    const double hd = xi[H] - xi[D];
    if (std::abs(hd) < 1e-12) return "H - D is zero: the model is degenerate";
    const double rho1 = (q[1] - q[0] + xi[Q02] - 2 * xi[S]) / 2;
    const double rho3 = (q[3] - q[2] + xi[Q04] - xi[Q03] - 2 * xi[S]) / 2;
    if (!(rho1 > 0) || !(rho3 > 0))
      return "the legs of a pair would cross (rho_1 or rho_3 not positive)";
    X[0] = (q[0] + q[1] + q[2] + q[3] + xi[Q02] + xi[Q03] + xi[Q04]) / 4;
    X[3] = (q[0] + q[1] + xi[Q02] - q[2] - xi[Q03] - q[3] - xi[Q04]) / 4;
    X[1] = (rho3 * rho3 - rho1 * rho1) / (4 * hd);
    const double rz = xi[L] * xi[L] - (X[1] + hd) * (X[1] + hd) - rho1 * rho1;
    if (!(rz > 0)) return "the legs are too short to reach each other (negative Z radicand)";
    X[2] = -std::sqrt(rz);
    return nullptr;
  }

 private:
  static constexpr double kMinRadicand = 1e-12;  // m^2: rho below 1 um is singular
  static constexpr double kPinionLength = 0.02;  // m, drawn only
};

using I4Model = KernelModel<I4Kernel>;

}  // namespace pmcal::i4

// Instantiated once per binary: in i4/model.cpp for the tests and benchmarks that
// link pmcal::kernel_i4, and in its plugin; elsewhere the Jet code is not compiled again.
extern template class pmcal::KernelModel<pmcal::i4::I4Kernel>;
