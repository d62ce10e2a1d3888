// Locating the camera from board poses: X_CB (the base frame in the camera frame)
// and X_ET (the board on the end-effector), with the end-effector placed by the
// DKM of a geometry. Used by the observers (to predict where rods and boards
// appear) and by the identification (as the start of the frame unknowns).
#pragma once

#include <functional>
#include <optional>
#include <utility>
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

/// Board poses locate the camera only up to a shift along a rotation axis that every
/// end-effector pose shares (an I4 turns about z_B only): camera and board offset then
/// move together along the null vector of initial_setup's translation system. Returns
/// that shift per metre, (dp_CB, dp_ET), or nothing when the poses fix it.
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> shared_axis_shift(
    const MechanismModel& model, const Eigen::VectorXd& xi, const Setup& setup,
    const std::vector<const Sample*>& with_boards);

/// `setup` shifted along shared_axis_shift() to where `score` (e.g. how well predicted
/// rod limbs meet image edges) is highest: a scan over up to the camera's distance each
/// way, then two finer ones (1 cm, 2 mm, 0.3 mm steps). `setup` itself if nothing is free.
Setup resolve_shared_axis(const MechanismModel& model, const Eigen::VectorXd& xi, const Setup& setup,
                          const std::vector<const Sample*>& with_boards,
                          const std::function<double(const Setup&)>& score);

}  // namespace pmcal
