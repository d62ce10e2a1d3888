#include "pmcal/core/observations.hpp"

#include "pmcal/core/so3.hpp"

namespace pmcal {

Matrix6d board_covariance(const BoardObservation& board) {
  if (board.covariance) return *board.covariance;
  return board.sigma.cwiseAbs2().asDiagonal();
}

Matrix6d rod_direction_point_covariance(const RodObservation& rod) {
  if (!rod.covariance) {
    Eigen::Matrix<double, 6, 1> v;
    v << Eigen::Vector3d::Constant(rod.sigma_u * rod.sigma_u),
        Eigen::Vector3d::Constant(rod.sigma_m * rod.sigma_m);
    return v.asDiagonal();
  }
  // p = u x m: dp = -[m]x du + [u]x dm.
  const Eigen::Vector3d m = rod.m_C.value_or(Eigen::Vector3d::Zero());
  Matrix6d T = Matrix6d::Zero();
  T.topLeftCorner<3, 3>().setIdentity();
  T.bottomLeftCorner<3, 3>() = -skew(m);
  T.bottomRightCorner<3, 3>() = skew(rod.u_C);
  return T * *rod.covariance * T.transpose();
}

std::vector<const Sample*> select(const std::vector<Sample>& samples, std::string_view set) {
  std::vector<const Sample*> out;
  for (const Sample& s : samples)
    if (s.set == set) out.push_back(&s);
  return out;
}

}  // namespace pmcal
