// Deliberately wrong mechanism kernels, each the I4 with one mistake of the kind a
// kernel author makes, for the tests of check_mechanism and `pmcal check`.
#pragma once

#include <string>

#include "i4_kernel.hpp"

namespace pmcal::testing {

/// J(2,3) = dq2/dZ is 1 % too large: the Jacobian disagrees with the IKM.
struct WrongJacobianKernel : i4::I4Kernel {
  static std::string Name() { return "wrong_jacobian"; }
  template <typename T>
  static void Jacobian(const T* xi, const T* X, T* J) {
    i4::I4Kernel::Jacobian(xi, X, J);
    J[1 * kPoseDim + 2] *= T(1.01);
  }
};

/// The carriage of leg 2 (rods 3 and 4) is placed with q1 instead of q2: the rods
/// disagree with the IKM.
struct WrongLegsKernel : i4::I4Kernel {
  static std::string Name() { return "wrong_legs"; }
  template <typename T>
  static void RodEnds(const T* xi, const T* X, T* ends) {
    i4::I4Kernel::RodEnds(xi, X, ends);
    T q[4];
    Ikm(xi, X, q);
    for (int rod : {2, 3}) ends[6 * rod] += q[0] - q[1];
  }
};

/// A workspace box the legs cannot reach anywhere (Z far below the base).
struct UnreachableKernel : i4::I4Kernel {
  static std::string Name() { return "unreachable"; }
  static PoseBox Workspace() {
    PoseBox box = i4::I4Kernel::Workspace();
    box.lower[2] = -11.0;
    box.upper[2] = -10.0;
    return box;
  }
};

}  // namespace pmcal::testing
