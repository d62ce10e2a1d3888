#include "pmcal/observers/legs/limbs.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace pmcal::legs {

void limb_planes(const Eigen::Vector3d& A, const Eigen::Vector3d& u, double r, Eigen::Vector3d& h1,
                 Eigen::Vector3d& h2) {
  const Eigen::Vector3d p0 = A - A.dot(u) * u;
  const double d0 = p0.norm();
  const Eigen::Vector3d e1 = p0 / d0, e2 = u.cross(e1);
  const double a = r / d0, b = std::sqrt(1.0 - a * a);
  h1 = a * e1 - b * e2;
  h2 = a * e1 + b * e2;
}

Eigen::Vector3d limb_plane_of_line(const Eigen::Vector2d& n0, const Eigen::Vector2d& centre,
                                   double offset, double angle, const Eigen::Vector3d& sign_of) {
  const Eigen::Vector2d n = Eigen::Rotation2Dd(angle) * n0;
  const double rho = n.dot(centre + offset * n0);
  Eigen::Vector3d h(n.x(), n.y(), -rho);
  h.normalize();
  return h.dot(sign_of) < 0 ? Eigen::Vector3d(-h) : h;
}

void axis_from_limbs(const Eigen::Vector3d& h1, const Eigen::Vector3d& h2, double r,
                     const Eigen::Vector3d& u_sign, Eigen::Vector3d& u, Eigen::Vector3d& p) {
  u = h1.cross(h2).normalized();
  if (u.dot(u_sign) < 0) u = -u;
  Eigen::Matrix3d M;
  M << h1.transpose(), h2.transpose(), u.transpose();
  p = M.partialPivLu().solve(Eigen::Vector3d(r, r, 0.0));
}

}  // namespace pmcal::legs
