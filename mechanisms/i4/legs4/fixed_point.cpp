#include "fixed_point.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace pmcal::legs4 {

namespace {

using Matrix32 = Eigen::Matrix<double, 3, 2>;
constexpr double kFloor = 1e-9;  ///< m

/// An orthonormal basis across u.
Matrix32 across(const Eigen::Vector3d& u) {
  const Eigen::Vector3d a = std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  Matrix32 E;
  E.col(0) = u.cross(a).normalized();
  E.col(1) = u.cross(E.col(0));
  return E;
}

/// The 2 x 2 information of line `l`'s crossing at the point p + t u.
Eigen::Matrix2d information(const MeasuredLine& l, const Matrix32& E, double t) {
  const Eigen::Matrix3d S_uu = l.cov.topLeftCorner<3, 3>(), S_up = l.cov.topRightCorner<3, 3>(),
                        S_pu = l.cov.bottomLeftCorner<3, 3>(),
                        S_pp = l.cov.bottomRightCorner<3, 3>();
  const Eigen::Matrix3d C = S_pp + t * (S_pu + S_up) + t * t * S_uu;
  // A floor of 1 nm keeps exact (zero-covariance) lines finite.
  const Eigen::Matrix2d C2 = E.transpose() * C * E + kFloor * kFloor * Eigen::Matrix2d::Identity();
  return C2.inverse();
}

}  // namespace

Eigen::Vector3d unweighted_intersection(const std::vector<MeasuredLine>& lines) {
  assert(lines.size() >= 2);
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const MeasuredLine& l : lines) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - l.u * l.u.transpose();
    M += P;
    b += P * l.p;
  }
  return M.ldlt().solve(b);
}

PivotFit fit_pivots(const std::vector<PivotLine>& lines, int rods, bool fit_d, bool unit_d,
                    const Eigen::Vector3d& d0) {
  assert(rods > 0);
  std::vector<Matrix32> E;
  for (const PivotLine& pl : lines) {
    assert(pl.rod >= 0 && pl.rod < rods);
    E.push_back(across(pl.line.u));
  }
  PivotFit fit;
  fit.J.assign(static_cast<std::size_t>(rods), Eigen::Vector3d::Zero());
  fit.d = d0;
  // Conditioning of each rod's joint: the unweighted normal matrix of its lines.
  std::vector<Eigen::Matrix3d> M(static_cast<std::size_t>(rods), Eigen::Matrix3d::Zero());
  std::vector<int> count(static_cast<std::size_t>(rods), 0);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    M[static_cast<std::size_t>(lines[k].rod)] += E[k] * E[k].transpose();
    ++count[static_cast<std::size_t>(lines[k].rod)];
  }
  fit.conditioning = std::numeric_limits<double>::infinity();
  for (int r = 0; r < rods; ++r)
    if (count[static_cast<std::size_t>(r)] > 0)
      fit.conditioning = std::min(
          fit.conditioning,
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M[static_cast<std::size_t>(r)])
                  .eigenvalues()[0] /
              count[static_cast<std::size_t>(r)]);

  std::vector<Eigen::Matrix2d> W(lines.size(), Eigen::Matrix2d::Identity());
  const auto solve = [&](bool with_d) {
    const int n = 3 * rods + (with_d ? 3 : 0);
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const PivotLine& pl = lines[k];
      // e = E^T (J + q d - p): the rows A over (J_rod, d) and the right-hand side E^T p'.
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, n);
      A.middleCols<3>(3 * pl.rod) = E[k].transpose();
      Eigen::Vector3d p = pl.line.p;
      if (with_d)
        A.rightCols<3>() = pl.q * E[k].transpose();
      else
        p -= pl.q * fit.d;
      N += A.transpose() * W[k] * A;
      b += A.transpose() * W[k] * (E[k].transpose() * p);
    }
    const Eigen::VectorXd x = N.ldlt().solve(b);
    for (int r = 0; r < rods; ++r) fit.J[static_cast<std::size_t>(r)] = x.segment<3>(3 * r);
    if (with_d) fit.d = x.tail<3>();
  };
  const auto joint_of = [&](const PivotLine& pl) -> Eigen::Vector3d {
    return fit.J[static_cast<std::size_t>(pl.rod)] + pl.q * fit.d;
  };
  const auto reweight = [&] {
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const double t = lines[k].line.u.dot(joint_of(lines[k]) - lines[k].line.p);
      W[k] = information(lines[k].line, E[k], t);
    }
  };
  solve(fit_d);
  for (int it = 0; it < 3; ++it) {
    reweight();
    solve(fit_d);
  }
  if (fit_d && unit_d) {
    fit.d.normalize();
    solve(false);
  }
  double sum_sq = 0;
  for (std::size_t k = 0; k < lines.size(); ++k)
    sum_sq += (E[k].transpose() * (joint_of(lines[k]) - lines[k].line.p)).squaredNorm();
  fit.rms_distance = std::sqrt(sum_sq / std::max<std::size_t>(lines.size(), 1));
  return fit;
}

}  // namespace pmcal::legs4
