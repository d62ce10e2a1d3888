// The Jacobian method of Renaud et al. 2004 (section III): base axes from the
// board (step 1), then the geometry minimising eq. (8),
//   F(xi) = sum_k || J(xi, q_k) - J_image_k ||^2,
// with each sample's residual whitened by the covariance of J_image_k that the
// leg-direction noise induces (maximum likelihood; the paper's unweighted form
// is the special case of equal, independent entries).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pmcal/identification/identifiability.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

/// Base axes in the camera frame: the columns of R_CB are x_B, y_B, z_B.
struct BaseAxes {
  Eigen::Matrix3d R_CB = Eigen::Matrix3d::Identity();
  double axes_angle_error = 0;  ///< rad: how far the measured x_B and z_B are from orthogonal
  /// Refine the orientation with the geometry, as the camera-rotation unknowns
  /// (frame_terms.hpp): set by estimate_base_axes when x_B was not measured but taken from
  /// a camera pose estimate; the jacobian identifier sets it always.
  bool refine = false;
};

/// Step 1 (section III.B.1): z_B is the board's rotation axis over `rotations`
/// (pure end-effector rotations, signed by the joint motion along the Jacobian's
/// column `rotation_coordinate`), x_B the board's direction of travel over
/// `translations` (equal displacements of every actuator), y_B = z_B x x_B.
/// With `R_CB_fallback` (for mechanisms whose equal displacements run along z_B,
/// such as the H4), x_B is its x axis made orthogonal to z_B and `translations` is
/// not read. Throws InputError if a set has fewer than two board poses or does not move.
BaseAxes estimate_base_axes(const MechanismModel& model, const Eigen::VectorXd& xi_nominal,
                            const std::vector<const Sample*>& rotations,
                            const std::vector<const Sample*>& translations,
                            int rotation_coordinate,
                            const Eigen::Matrix3d* R_CB_fallback = nullptr);

/// One sample's measured Jacobian: the entries of vec(J) (row-major) that the
/// leg directions determine, and the whitening W with W Cov W^T = I.
struct MeasuredJacobian {
  Eigen::VectorXd q;
  std::vector<int> entries;
  Eigen::VectorXd J_image;
  Eigen::MatrixXd W;
  /// With BaseAxes::refine: the legs' mean directions in R_C and the axes they were
  /// put in R_B with, so that J_image can follow the camera-rotation unknowns.
  std::vector<Eigen::Vector3d> u_C;
  Eigen::Matrix3d R_CB = Eigen::Matrix3d::Identity();
  Eigen::VectorXd xi_nominal;
};

/// Whether row i of J is leg i's line (u_i, (B_i - p_BE) x u_i) in twist coordinates,
/// as when each actuator sets the length of one rod (a Gough-Stewart platform):
/// checked against the model's J at poses of its workspace box. Such mechanisms
/// get the generalised Jacobian method, line_jacobian_blocks (frame_terms.hpp).
bool jacobian_rows_are_leg_lines(const MechanismModel& model, const Eigen::VectorXd& xi);

/// J_image_k for every sample that sees every leg, from its rods' directions
/// rotated into the base frame (two rods of a leg are averaged).
std::vector<MeasuredJacobian> measure_jacobians(const MechanismModel& model,
                                                const Eigen::VectorXd& xi_nominal,
                                                const BaseAxes& axes,
                                                const std::vector<const Sample*>& samples);

/// Whitened residuals W (J(xi, DKM(xi, q))[entries] - J_image), and optionally
/// their Jacobian with respect to all of xi (rows: residuals, columns: xi). With
/// `nu` (the 12 frame unknowns) and measured.u_C set, J_image is recomputed with the
/// base axes exp([w_c]x) R_CB, and dr_dnu (residuals x 12) is filled.
Eigen::VectorXd jacobian_residuals(const MechanismModel& model, const Eigen::VectorXd& xi,
                                   const MeasuredJacobian& measured,
                                   Eigen::MatrixXd* dr_dxi = nullptr,
                                   const Eigen::VectorXd* nu = nullptr,
                                   Eigen::MatrixXd* dr_dnu = nullptr);

/// One residual block per measured Jacobian, independent of the nuisance unknowns
/// except for the camera rotation when the axes are refined. `model` must outlive
/// the blocks.
std::vector<ResidualBlock> jacobian_blocks(const MechanismModel& model,
                                           std::vector<MeasuredJacobian> measured);

}  // namespace pmcal
