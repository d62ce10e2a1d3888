// A planar biglide: two linear actuators along x_B, each carrying a rod to one
// point end-effector. A template for out-of-tree mechanism plugins.
//
// Base frame R_B: x_B along the actuators' common line (at height 0), z_B up.
// Actuator i moves its joint A_i = (q_i + q0_i, 0, 0); the rods A_1 E and A_2 E
// have lengths L1 and L2; the end-effector E = (x, 0, z) hangs below, z < 0,
// with A_1 left of E and A_2 right of it:
//   q1 = x - sqrt(L1^2 - z^2) - q01,   q2 = x + sqrt(L2^2 - z^2) - q02.
// Singular where a rod is vertical (|z| = L_i) or both are horizontal (z = 0).
#include <cmath>
#include <string>
#include <vector>

#include "pmcal/core/kernel_model.hpp"
#include "pmcal/core/plugin.hpp"

namespace biglide {

struct BiglideKernel {
  static constexpr int kActuators = 2;
  static constexpr int kPoseDim = 2;
  static constexpr int kParams = 5;
  static constexpr int kRods = 2;
  enum Param { Q01, Q02, L1, L2, ROD_RADIUS };

  static std::string Name() { return "biglide"; }
  static std::vector<std::string> PoseNames() { return {"x", "z"}; }
  static std::vector<pmcal::ParameterInfo> Parameters() {
    return {
        {"q01", 0.0, "m", "encoder offset of actuator 1 (defines the origin of x_B)", true},
        {"q02", 0.6, "m", "encoder offset of actuator 2"},
        {"L1", 0.5, "m", "length of rod A_1 E"},
        {"L2", 0.5, "m", "length of rod A_2 E"},
        {"rod_radius", 0.01, "m", "radius of each rod", true},
    };
  }
  static pmcal::PoseBox Workspace() {
    return {Eigen::Vector2d(-0.2, -0.45), Eigen::Vector2d(0.2, -0.2)};
  }

  // Horizontal reach of each rod, rho_i = sqrt(L_i^2 - z^2) (rod A_i E, projected on x_B).
  template <typename T>
  static int Ikm(const T* xi, const T* X, T* q) {
    using std::sqrt;
    const T& x = X[0];
    const T& z = X[1];
    const T r1 = xi[L1] * xi[L1] - z * z;
    const T r2 = xi[L2] * xi[L2] - z * z;
    if (!(r1 > T(kMinRadicand))) return 1;  // also guards the Jets' sqrt(0)
    if (!(r2 > T(kMinRadicand))) return 2;
    q[0] = x - sqrt(r1) - xi[Q01];
    q[1] = x + sqrt(r2) - xi[Q02];
    return 0;
  }

  // J = dq/dX: row i is (1, +-z / rho_i).
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    using std::sqrt;
    const T& z = X[1];
    const T rho1 = sqrt(xi[L1] * xi[L1] - z * z);
    const T rho2 = sqrt(xi[L2] * xi[L2] - z * z);
    J[0] = T(1);
    J[1] = z / rho1;
    J[2] = T(1);
    J[3] = -z / rho2;
  }

  // Rod i runs from A_i on its actuator to E.
  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    T q[2];
    Ikm(xi, X, q);
    const T q0[2] = {xi[Q01], xi[Q02]};
    for (int i = 0; i < kRods; ++i) {
      T* e = ends + 6 * i;
      e[0] = q[i] + q0[i];  // A_i
      e[1] = T(0);
      e[2] = T(0);
      e[3] = X[0];  // B_i = E
      e[4] = T(0);
      e[5] = X[1];
    }
  }

  template <typename T>
  static void EndEffector(const T*, const T* X, T* p_BE, T* R_BE) {
    p_BE[0] = X[0];
    p_BE[1] = T(0);
    p_BE[2] = X[1];
    for (int k = 0; k < 9; ++k) R_BE[k] = T(k % 4 == 0 ? 1 : 0);  // identity
  }

  static int RodLeg(int rod) { return rod; }
  static double RodRadius(const double* xi, int) { return xi[ROD_RADIUS]; }
  // No Dkm: KernelModel then solves the DKM by Newton from the workspace centre.

 private:
  static constexpr double kMinRadicand = 1e-12;  // m^2
};

using BiglideModel = pmcal::KernelModel<BiglideKernel>;

}  // namespace biglide

PMCAL_MECHANISM_PLUGIN(biglide::BiglideModel, "biglide", "0.1.0",
                       "planar biglide: two linear actuators, two rods, a point end-effector")
