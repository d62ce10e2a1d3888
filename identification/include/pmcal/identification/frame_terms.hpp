// Error terms that compare the model with what the camera measures in its own
// frame: the end-effector (IKM) term, residuals q_k - IKM(X_k, xi) with X_k from
// the board pose (Renaud et al. 2003, the paper's reference [8]), and the legs
// term, each rod's axis line against the model's. Both estimate the camera pose
// X_CB and, for the board, its offset X_ET with the geometry.
#pragma once

#include <string>
#include <vector>

#include "pmcal/identification/identify.hpp"
#include "pmcal/core/camera_pose.hpp"
#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"
#include "pmcal/identification/simulate.hpp"

namespace pmcal {

/// The nuisance unknowns of the frame terms: 12 values, small corrections of a
/// reference setup, X_CB = (exp([w_c]x) R_CB0, p_CB0 + t_c) and
/// X_ET = (exp([w_b]x) R_ET0, p_ET0 + t_b), in the order (w_c, t_c, w_b, t_b).
struct FrameUnknowns {
  Setup reference;
  static std::vector<std::string> names();
  Nuisance start() const { return {names(), Eigen::VectorXd::Zero(12)}; }
  Setup at(const Eigen::VectorXd& nu) const;
};

/// One IKM block per sample with a board pose. Residuals: q_k - IKM(xi, X_k) and
/// the part of the measured end-effector frame the model cannot reach (an I4's
/// tilt), whitened by the covariance the board noise gives them at (xi, unknowns).
std::vector<ResidualBlock> ikm_blocks(const MechanismModel& model, const Eigen::VectorXd& xi,
                                      const FrameUnknowns& unknowns,
                                      const std::vector<const Sample*>& samples);

/// One legs block per observed rod: the predicted direction's components
/// orthogonal to the measured one and, when the line's position was measured, the
/// offset of its point nearest the camera centre from the predicted line; whitened by
/// the observation's covariance (rod_direction_point_covariance).
std::vector<ResidualBlock> leg_blocks(const MechanismModel& model, const FrameUnknowns& unknowns,
                                      const std::vector<const Sample*>& samples);

/// The Jacobian method for mechanisms whose Jacobian rows are their legs' lines
/// (jacobian_rows_are_leg_lines, jacobian_method.hpp): one block per observed rod,
/// the model's row (u, B x u) of the twist-space Jacobian, B x u the moment about
/// R_B's origin, minus the observed line put in R_B by the camera unknowns; whitened
/// by the covariance the leg noise gives it at `xi_start` (4 residuals, or 2 when only
/// the direction was measured).
std::vector<ResidualBlock> line_jacobian_blocks(const MechanismModel& model,
                                                const Eigen::VectorXd& xi_start,
                                                const FrameUnknowns& unknowns,
                                                const std::vector<const Sample*>& samples);

}  // namespace pmcal
