// Locating the camera from board poses: X_CB (the base frame in the camera frame)
// and X_ET (the board on the end-effector), with the end-effector placed by the
// DKM of a geometry. Used by the observers (to predict where rods and boards
// appear) and by the identification (as the start of the frame unknowns).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

/// A first estimate of the camera pose and the board offset from the board poses
/// of `samples`, with the end-effector placed by the DKM of `xi`: rotation by
/// Kabsch on the positions, then translations by linear least squares.
Setup initial_setup(const MechanismModel& model, const Eigen::VectorXd& xi,
                    const std::vector<const Sample*>& samples);

/// Refines an estimate such as initial_setup's (from positions only) with the board
/// rotations too: Gauss-Newton on X_CT_k = X_CB X_BE_k X_ET, residuals in mm and
/// mrad, minimum-norm steps (a shared rotation axis leaves one direction free).
Setup refine_setup(const MechanismModel& model, const Eigen::VectorXd& xi, Setup setup,
                   const std::vector<const Sample*>& with_boards);

}  // namespace pmcal
