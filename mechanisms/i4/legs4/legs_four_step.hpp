// The legs-observation calibration of the I4 in four steps (Renaud et al. 2004,
// section IV.A.2, after their reference [9]): joint centres from locked
// actuators, then (q02, q03, q04, H) by eq. (9)-(10), L by eq. (11), S and D.
// Everything is measured in the camera frame C; no camera pose is estimated.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"
#include "pmcal/core/parameters.hpp"
#include "pmcal/identification/simulate.hpp"  // locked_set_name, locked_actuator_set

namespace pmcal {

struct FourStepResult {
  /// `nominal` with H, q02, q03, q04, S, D and L replaced by the four steps'
  /// estimates; the other parameters keep their nominal values.
  ParameterSet geometry;
  /// The base frame's axes in C: x_B along the actuators (towards increasing q),
  /// z_B the normal of the plane of the A_i, oriented so that the legs hang below
  /// it (the plate is at Z < 0), y_B = z_B x x_B.
  Eigen::Vector3d x_B_C, y_B_C, z_B_C;
  /// p_CoAi_C at q_i = 0, i = 1..4 (step 1).
  std::vector<Eigen::Vector3d> A0_C;
  /// Step 1, per actuator: the locked encoder values and the joint centres A_i
  /// (midpoints of the two rods' joints) found there, in C.
  std::vector<std::vector<double>> locked_q;
  std::vector<std::vector<Eigen::Vector3d>> locked_A_C;
  /// Step 1: RMS distance (m) of the rod lines to the joint points they should meet.
  double joint_residual = 0;
  /// Step 2: RMS of the eq. (9) residuals V_p . V_q|C - V_p . V_q|B at the solution (m^2).
  double dot_residual = 0;
  /// Step 3: RMS over the poses of |B_1 B_2| - 2 S and |B_3 B_4| - 2 S (m).
  double L_residual = 0;
  /// Step 4: standard deviations over the identification poses of the per-pose
  /// estimates of S and D (m).
  double S_sd = 0, D_sd = 0;
  int identification_poses = 0;
};

/// The four-step legs-only calibration of the I4 (section IV.A.2).
///
/// Reads, from `samples`, the sets locked_1 .. locked_4 (step 1: actuator i held
/// at an encoder value while the end-effector moves, at two or more locked values,
/// grouped by the samples' q_i, each with at least 2 poses) and the set
/// "identification" (steps 3 and 4, at least 2 poses). Step 1 uses the locked rods
/// whose line position (moment m_C) was measured, at least 2 per rod and locked value;
/// steps 3 and 4 only the directions.
///
/// Step 1: each rod of a locked leg pivots about its base-side joint J_r, which moves
/// along the actuators' common direction x_B: J_r + q x_B for every rod and every line
/// of the locked sets in one least squares, each line weighted by its covariance at the
/// joint (fixed_point.hpp); A_i(0) is the midpoint of the leg's two joints.
/// Step 2, eq. (9)-(10): q02, q03, q04, H by Gauss-Newton on the six dot products
/// of V = (O A_2, O A_3, O A_4), O = A_1(0).
/// Step 3, eq. (11): B_i = A_i(q) + L u_i (u_i the mean direction of the leg's
/// two rods, A_i from the step-2 model placed in C); L and S by Gauss-Newton on
/// |B_1 B_2| - 2 S and |B_3 B_4| - 2 S over the poses, from the nominal L and S.
/// Step 4: S = |B_1 B_2| / 2 = |B_3 B_4| / 2 and 2 D = y_B . (B_3 - B_1) =
/// y_B . (B_4 - B_2), averaged over the poses.
///
/// Throws InputError for a mechanism other than the I4, a missing or too small
/// set (naming it), a single locked value, a locked rod with fewer than 2 line positions, or lines that
/// do not determine a point (parallel lines); NumericalError if step 2 or 3 fails.
FourStepResult legs_four_step(const MechanismModel& model, const ParameterSet& nominal,
                              const std::vector<Sample>& samples);

}  // namespace pmcal
