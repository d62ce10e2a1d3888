#include "pmcal/observers/legs/axis.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "pmcal/core/so3.hpp"
#include "pmcal/observers/legs/limbs.hpp"

namespace pmcal::legs {

AxisEstimate assemble_axis(const LineFit& l1, const LineFit& l2, const Eigen::Vector3d h_pred[2],
                           double r, const Eigen::Vector3d& u_sign, Eigen::Matrix4d cov_lines,
                           double f) {
  // Eq. 7 and the axis point nearest C; covariance by numerical derivatives
  // with respect to each line's offset and angle about its centre.
  const auto solve = [&](const Eigen::Vector4d& d, Eigen::Vector3d& u, Eigen::Vector3d& p) {
    const Eigen::Vector3d h1 = limb_plane_of_line(l1.n, l1.centre, d[0], d[1], h_pred[0]);
    const Eigen::Vector3d h2 = limb_plane_of_line(l2.n, l2.centre, d[2], d[3], h_pred[1]);
    axis_from_limbs(h1, h2, r, u_sign, u, p);
  };
  AxisEstimate axis;
  Eigen::Vector3d &u = axis.u, &p = axis.p;
  solve(Eigen::Vector4d::Zero(), u, p);
  Eigen::Matrix<double, 6, 4> J;
  for (int i = 0; i < 4; ++i) {
    const double step = 1e-3 * std::sqrt(cov_lines(i, i));
    Eigen::Vector4d d = Eigen::Vector4d::Zero();
    Eigen::Vector3d up, pp, um, pm;
    d[i] = step;
    solve(d, up, pp);
    d[i] = -step;
    solve(d, um, pm);
    J.block<3, 1>(0, i) = (up - um) / (2 * step);
    J.block<3, 1>(3, i) = (pp - pm) / (2 * step);
  }
  // The apparent width, hence the range, has a bias of its own: the two limbs move
  // apart together when the blur or the shading is not the model's. Of the two
  // offset modes (o1 + o2, o1 - o2) the width is the one that moves p along itself.
  Eigen::Vector4d width_mode(1, 0, 1, 0), shift_mode(1, 0, -1, 0);
  if (std::abs(p.normalized().dot(J.bottomRows<3>() * shift_mode)) >
      std::abs(p.normalized().dot(J.bottomRows<3>() * width_mode)))
    std::swap(width_mode, shift_mode);
  cov_lines += std::pow(kWidthBiasPx / f, 2) * width_mode * width_mode.transpose();
  // Constructed, not assigned: Eigen evaluates an assigned product through a temporary,
  // which changed the last bit of some entries.
  const Eigen::Matrix<double, 6, 6> cov = J * cov_lines * J.transpose();
  axis.cov = cov;
  axis.var_u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(axis.cov.topLeftCorner<3, 3>())
                   .eigenvalues()(2);
  axis.var_p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(axis.cov.bottomRightCorner<3, 3>())
                   .eigenvalues()(2);
  return axis;
}

RodObservation rod_observation(int rod, const AxisEstimate& axis) {
  const Eigen::Vector3d &u = axis.u, &p = axis.p;
  RodObservation obs;
  obs.rod = rod;
  obs.u_C = u;
  obs.m_C = p.cross(u);
  obs.sigma_u = std::max(std::sqrt(axis.var_u), 1e-9);
  obs.sigma_m = std::max(std::sqrt(axis.var_p), 1e-9);
  // Of (u, m), m = p x u: dm = [p]x du - [u]x dp.
  Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Zero();
  T.topLeftCorner<3, 3>().setIdentity();
  T.bottomLeftCorner<3, 3>() = skew(p);
  T.bottomRightCorner<3, 3>() = -skew(u);
  obs.covariance = T * axis.cov * T.transpose();
  return obs;
}

void direction_only(RodObservation& obs) {
  obs.m_C.reset();
  obs.covariance->bottomRows<3>().setZero();
  obs.covariance->rightCols<3>().setZero();
  *obs.covariance *= 4.0;
  obs.sigma_u *= 2.0;
}

}  // namespace pmcal::legs
