// Line and axis assembly: a rod's axis (u, p) and its covariance from its two limb lines
// (eq. 7), and the observation (u, m = p x u) written to leg_lines.csv.
#pragma once

#include <Eigen/Core>

#include "pmcal/core/observations.hpp"
#include "pmcal/observers/legs/line_fit.hpp"

namespace pmcal::legs {

/// Bias (px) of the two limbs moving apart together, added to the width mode of the lines.
constexpr double kWidthBiasPx = 0.04;

/// A rod's axis in C: direction u, the point p nearest C, the covariance of (u, p).
struct AxisEstimate {
  Eigen::Vector3d u, p;
  Eigen::Matrix<double, 6, 6> cov;
  double var_u = 0.0, var_p = 0.0;  ///< largest eigenvalues of the two diagonal blocks
};

/// The axis from the limb lines l1, l2 (normalised coordinates; their planes signed as the
/// predicted h_pred[0], h_pred[1]) and the radius r (eq. 7), u signed as u_sign. `cov_lines`
/// is the covariance of (offset, angle) of l1 then l2 about their centres; the width bias
/// kWidthBiasPx is added to it; f is pixels per normalised unit. The covariance is by
/// central differences; not finite when the lines give no axis.
AxisEstimate assemble_axis(const LineFit& l1, const LineFit& l2, const Eigen::Vector3d h_pred[2],
                           double r, const Eigen::Vector3d& u_sign, Eigen::Matrix4d cov_lines,
                           double f);

/// The observation of rod `rod`: u, m = p x u and the covariance of (u, m).
RodObservation rod_observation(int rod, const AxisEstimate& axis);

/// Keeps only the direction of a rod whose edges are partly its parallel neighbour's. The
/// two limbs then belong to different cylinders, which the limb model does not know:
/// measured, their direction errors are twice the sd of a rod's own (chi-square 5 to 11 on
/// 2 degrees of freedom, test_observers), so the variance is taken 4 times larger.
void direction_only(RodObservation& obs);

}  // namespace pmcal::legs
