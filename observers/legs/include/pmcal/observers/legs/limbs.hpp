// Limb geometry of a cylinder seen from the camera centre C (Renaud et al. 2004, eq. 6-7):
// the two planes through C tangent to the cylinder, and the axis back from two such planes.
// All vectors in the camera frame C.
#pragma once

#include <Eigen/Core>

namespace pmcal::legs {

/// Limb planes of the cylinder of axis A + t u (u unit) and radius r seen from C (eq. 6):
/// unit normals h1, h2 with h_j . p = r for the axis points p, and h1 x h2 along u.
/// The axis must not pass through C (|A - (A . u) u| > r).
void limb_planes(const Eigen::Vector3d& A, const Eigen::Vector3d& u, double r, Eigen::Vector3d& h1,
                 Eigen::Vector3d& h2);

/// The unit plane normal h of the image line n . x = n . centre (normalised coordinates,
/// n unit) moved by `offset` along n and turned by `angle` about `centre`, signed to
/// have h . sign_of >= 0.
Eigen::Vector3d limb_plane_of_line(const Eigen::Vector2d& n, const Eigen::Vector2d& centre,
                                   double offset, double angle, const Eigen::Vector3d& sign_of);

/// Axis direction u = h1 x h2 / |h1 x h2| (eq. 7), signed as u_sign, and the axis point
/// p nearest C, solving [h1; h2; u] p = [r; r; 0].
void axis_from_limbs(const Eigen::Vector3d& h1, const Eigen::Vector3d& h2, double r,
                     const Eigen::Vector3d& u_sign, Eigen::Vector3d& u, Eigen::Vector3d& p);

}  // namespace pmcal::legs
