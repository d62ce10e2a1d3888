// Step 1 of the four-step legs method: the joints that the rod lines of a locked leg
// pivot about, found by least squares on the measured lines. Points and directions in C.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pmcal::legs4 {

/// A measured line: unit direction u, its point p nearest the camera centre, and the
/// covariance of (u, p) (rod_direction_point_covariance, observations.hpp).
struct MeasuredLine {
  Eigen::Vector3d u, p;
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Identity();
};

/// The point x minimising the sum of squared distances to `lines`, all alike:
/// sum (I - u u^T) x = sum (I - u u^T) p. At least two non-parallel lines.
Eigen::Vector3d unweighted_intersection(const std::vector<MeasuredLine>& lines);

/// Line `line` of rod `rod`, measured with the rod's joint at J_rod + q d (q: the locked
/// encoder value; d: the actuator's direction per unit of q).
struct PivotLine {
  int rod = 0;
  double q = 0.0;
  MeasuredLine line;
};

struct PivotFit {
  std::vector<Eigen::Vector3d> J;  ///< J_rod, the joint at q = 0
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  /// RMS over the lines of the distance from the line to its joint (m).
  double rms_distance = 0.0;
  /// Smallest eigenvalue of the normal matrix of the unweighted fit divided by the number of
  /// lines: near 0 when the lines of a rod do not determine its joint (parallel lines).
  double conditioning = 0.0;
};

/// Every joint and the common direction d in one weighted least squares of all the lines:
/// line k crosses its joint x_k = J_rod + q_k d at the distance e_k = E_k^T (x_k - p_k)
/// (E_k: an orthonormal basis across u_k), weighted by the inverse of its covariance
/// E^T (S_pp + t (S_pu + S_up) + t^2 S_uu) E, t = u . (x_k - p_k) (the line moved by dp and
/// turned by du about p). Linear in (J, d) for given weights: solved, weights recomputed at the
/// solution, three times. With `unit_d`, d is then normalised and the J solved again with it
/// held. `rods`: the number of joints (rod indices 0 .. rods - 1); with `fit_d` false, d is
/// held at `d0` (every line its own rod at q = 0 gives the weighted intersection of lines).
PivotFit fit_pivots(const std::vector<PivotLine>& lines, int rods, bool fit_d, bool unit_d,
                    const Eigen::Vector3d& d0 = Eigen::Vector3d::Zero());

}  // namespace pmcal::legs4
