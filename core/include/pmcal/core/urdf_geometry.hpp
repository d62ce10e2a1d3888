// What a mechanism's URDF carries (docs/urdf.md): a small, mechanism-agnostic
// description of its geometry, from which the framework writes and reads the URDF
// (pmcal/urdf/urdf.hpp). A kernel gives it (`Urdf`) and inverts it (`FromUrdf`); it never
// writes XML.
//
// Frames: R_B the base, E the end-effector (MechanismModel::end_effector), P_k the
// frame of platform part k (a rigid body of the travelling plate).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include "pmcal/core/error.hpp"

namespace pmcal {

/// One leg: its actuator, its base-side joint centre A, its rod or rods, and its
/// platform-side joint centre B. All at actuator value q = 0 and in R_B, except B,
/// which is in the frame of the platform part the leg ends on.
struct UrdfLeg {
  enum class Actuator {
    kPrismatic,     ///< a carriage sliding along axis_B carries A; the rod A B has a fixed length
    kRevolute,      ///< a crank turning about axis_B (through p_BO) carries A; fixed-length rod
    kPrismaticRod,  ///< the rod extends: |A B| = rod_length + q; A is fixed on the base
  };
  Actuator actuator = Actuator::kPrismatic;
  /// Actuator axis (unit) and a point of it, the actuator joint's origin. Unused by
  /// kPrismaticRod, whose actuator slides along the rod.
  Eigen::Vector3d axis_B = Eigen::Vector3d::UnitX();
  Eigen::Vector3d p_BO = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_BA = Eigen::Vector3d::Zero();  ///< A at q = 0
  /// Revolute joints that stand for the passive joint at A and at B: 2 (universal
  /// joint, or the end of a parallelogram) or 3 (spherical). URDF has no spherical joint.
  int base_revolutes = 2;
  int platform_revolutes = 2;
  int part = 0;                                    ///< platform part the leg ends on
  Eigen::Vector3d p_PB = Eigen::Vector3d::Zero();  ///< B, in that part's frame
  double rod_length = 0.0;                         ///< |A B|; for kPrismaticRod, its value at q = 0
  double rod_radius = 0.0;
  /// 0: one rod. > 0: a parallelogram, two rods offset by -+rod_spacing/2 along
  /// spacing_axis_B. The axis orients the drawing only; the reader does not return it.
  double rod_spacing = 0.0;
  Eigen::Vector3d spacing_axis_B = Eigen::Vector3d::UnitX();
};

/// A cylinder drawn on the end-effector link whose size carries a parameter (the I4's
/// pinion radius) or depends on one (the H4's central bar).
struct UrdfCylinder {
  std::string name;  ///< the URDF visual's name
  double radius = 0.0;
  double length = 0.0;
  Eigen::Isometry3d X_EC = Eigen::Isometry3d::Identity();  ///< cylinder frame in E; axis z_C
};

/// The whole description, for a geometry xi drawn at one pose X.
///
/// Invariant (checked by the writer): one leg per actuator, in actuator order; every
/// leg's `part` indexes X_EP; some leg ends on part 0 (the first such leg carries
/// the platform in the URDF tree).
struct UrdfGeometry {
  std::vector<UrdfLeg> legs;
  /// X_EP_k: pose of platform part k in the end-effector frame, at the pose X.
  std::vector<Eigen::Isometry3d> X_EP;
  std::vector<UrdfCylinder> cylinders;

  /// The cylinder named `name`; InputError if there is none.
  const UrdfCylinder& cylinder(std::string_view name) const {
    for (const UrdfCylinder& c : cylinders)
      if (c.name == name) return c;
    throw InputError(fmt::format("no cylinder named '{}' in the URDF description", name));
  }
};

}  // namespace pmcal
