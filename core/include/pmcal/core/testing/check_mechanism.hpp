// check_mechanism: what a mechanism author runs on a kernel (`pmcal check MECH`).
//
// On seeded random workspace poses it checks every function of a MechanismModel
// against a truth computed another way: the analytic Jacobian against the IKM's
// automatic derivative; DKM(IKM(X)) = X and IKM(DKM(q)) = q; every derivative
// against central differences; the rods against the IKM (B fixed on the platform,
// A moved by its own actuator only, lengths constant or following the actuator);
// jacobian_from_directions, the URDF round trip and pose_from_end_effector where
// the mechanism declares them. Failures are reported, never thrown: a kernel that
// throws or leaves the workspace is a failed check naming the function and pose.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pmcal/core/mechanism.hpp"

namespace pmcal::testing {

struct CheckOptions {
  int poses = 20;                ///< random workspace poses (sample_workspace)
  std::uint64_t seed = 1;        ///< of the poses
  double tolerance_scale = 1.0;  ///< multiplies every tolerance
  int failures_listed = 5;       ///< messages kept per check; the count is always kept
};

/// One check: a function of the model against an independent truth.
struct CheckResult {
  std::string name;        ///< the function and what it is checked against
  bool applicable = true;  ///< false: the mechanism does not declare the function
  std::string note;        ///< why it is not applicable, or what was skipped
  int poses = 0;           ///< poses it ran on
  int compared = 0;        ///< values compared
  double worst_error = 0.0, worst_tolerance = 0.0;  ///< at the worst error / tolerance
  int failure_count = 0;
  /// The first failures, each naming the function, the pose, the entry, the error
  /// and its tolerance.
  std::vector<std::string> failures;
  bool passed() const { return failure_count == 0; }
};

struct MechanismCheckReport {
  std::string mechanism;
  std::vector<Eigen::VectorXd> poses;
  std::vector<CheckResult> checks;
  bool passed() const;
  /// One line per check: its status, worst error and tolerance.
  std::string summary() const;
};

/// Checks `model` at geometry `xi` on `options.poses` workspace poses.
/// Throws InputError only for a geometry of the wrong size or not finite.
MechanismCheckReport check_mechanism(const MechanismModel& model, const Eigen::VectorXd& xi,
                                     const CheckOptions& options = {});

}  // namespace pmcal::testing
